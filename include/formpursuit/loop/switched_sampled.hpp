#pragma once
/// @file
/// The sampled-data law of model.md section 9 on a switching topology (section 10): the graph
/// at sample k is sigma(kT). Between two samples the held flow does not depend on the graph
/// (u = K z is held, the estimators are constant), so the loop switches only at sampling
/// instants: the sample-aligned intervals of constant graph, each run by the sampled
/// integrator of its graph (the exact one-period transition Ad_g, or CVODE re-initialised at
/// every sample), one after the other from the state the previous one reached.

#include <memory>
#include <vector>

#include "formpursuit/loop/switched_loop.hpp"

namespace formpursuit {

/// The intervals of constant sigma(kT): from sample k_j on (start k_j T), graph g_j, for the
/// samples up to t_end; consecutive equal graphs merged.
/// @throws UsageError beyond kMaxSwitchingIntervals.
std::vector<SwitchedInterval> sampled_switched_intervals(const Switching& switching, double t_end, double T);

/// The switched sampled loop as one Integrator: per graph g the sampled integrator of
/// ClosedLoopSystem(scenario on g) (exact: make_sampled_integrator(sampled_transition, hold);
/// else make_sampled_cvode_integrator with `options`), run over `intervals`. Name
/// "switched-sampled-exact" / "switched-sampled-cvode-bdf|adams".
std::unique_ptr<Integrator> make_switched_sampled_integrator(const Scenario& scenario, const NetworkDesign& design,
                                                             const SwitchedLoop& loop, double T,
                                                             std::vector<SwitchedInterval> intervals, bool exact,
                                                             const CvodeOptions& options);

}  // namespace formpursuit
