#pragma once
/// @file
/// The switched closed loop (model.md section 10): the robust IMC loop in physical
/// coordinates on each graph of the scenario's `switching` block, x' = A_{sigma(t)} x. Only the
/// estimator rows (eta_i, theta_b) differ between the graphs; the layout (which depends on the
/// seer set only), the output maps and x(0) are those of the reference loop.

#include <memory>
#include <vector>

#include "formpursuit/certify/switched.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/ode/integrate.hpp"
#include "formpursuit/ode/switched.hpp"

namespace formpursuit {

struct SwitchedLoop {
  std::vector<SparseMatrixCSR> A;     ///< per graph of Switching::graphs, physical layout
  std::vector<GraphAnalysis> graphs;  ///< analyze_graph of each graph (gmres groups)
  SwitchedCertificate certificate;    ///< certify_switching of the scenario
};

/// A_g = assemble_physical on every graph g with the reference loop's layout, and the
/// switched certificate.
/// @throws std::invalid_argument unless the scenario switches and `reference` is the robust
///         loop in physical coordinates.
SwitchedLoop assemble_switched_loop(const Scenario& scenario, const NetworkCertificate& reference_certificate,
                                    const ClosedLoopSystem& reference);

/// The signal's intervals over [0, t_end] in the integrator's form.
/// @throws UsageError beyond kMaxSwitchingIntervals.
std::vector<SwitchedInterval> switched_intervals(const Switching& switching, double t_end);

/// The run's integrator: the exact propagator (one expm per distinct (graph, step)) when
/// `exact`, CVODE re-initialised at every switch otherwise (`options`; with gmres, the
/// preconditioner groups of each graph).
std::unique_ptr<Integrator> make_switched_loop_integrator(const SwitchedLoop& loop, const StateLayout& layout,
                                                          std::vector<SwitchedInterval> intervals, bool exact,
                                                          const CvodeOptions& options);

}  // namespace formpursuit
