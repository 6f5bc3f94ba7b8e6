#pragma once
/// @file
/// Switched linear systems: x' = A_{sigma(t)} x with a piecewise-constant signal sigma, given
/// as the intervals of constant topology (start_j, system_j), each lasting until the next
/// start. The state is continuous at a switch; the integrator never steps across one.
///   - CVODE: one Integrator per system (make_cvode_integrator); every interval is one
///     integrate() call from its start (CVODE initialised afresh there, no multistep history
///     crosses the switch) with the stop time at its end.
///   - exact: x(t + h) = expm(A_g h) x(t), one expm per distinct (system, h), cached for the
///     whole run (a periodic schedule on a regular output grid needs a handful).
/// An output time within 1e-12 max(1, |t_end|) of a switching instant is that instant.
/// With one interval the run is exactly the underlying integrator's on the same times.

#include <memory>
#include <vector>

#include "formpursuit/ode/integrate.hpp"

namespace formpursuit {

/// From `start` on (until the next interval's start), system `system` is active.
struct SwitchedInterval {
  double start{0.0};
  std::size_t system{0};
};

/// CVODE (or any per-system integrator) over the intervals. Statistics are summed over the
/// intervals; `restarts` counts the intervals integrated. Name "switched-" + the first
/// system's integrator name.
/// @throws std::invalid_argument unless there is at least one system and one interval, the
///         starts increase strictly, the first is <= the first output time and every system
///         index is in range.
std::unique_ptr<Integrator> make_switched_integrator(std::vector<std::unique_ptr<Integrator>> systems,
                                                     std::vector<SwitchedInterval> intervals);

/// The exact propagator over the intervals (structured, ode/structured_propagator.hpp: the
/// fixed loop's arithmetic; blocks cached per (system, step)). Name "switched-expm";
/// `expm_evaluations` counts the distinct steps per system.
/// @throws std::invalid_argument as make_switched_integrator, or unless the matrices are
///         square and of one size.
std::unique_ptr<Integrator> make_switched_exact_integrator(const std::vector<SparseMatrixCSR>& systems,
                                                           std::vector<SwitchedInterval> intervals);

}  // namespace formpursuit
