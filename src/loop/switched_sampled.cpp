#include "formpursuit/loop/switched_sampled.hpp"

#include <cmath>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/limits.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "formpursuit/model/switching.hpp"

namespace formpursuit {

std::vector<SwitchedInterval> sampled_switched_intervals(const Switching& switching, double t_end, double T) {
  std::vector<SwitchedInterval> out;
  // The first sample at or after a time (a time within 1e-9 of a sample is that sample, as
  // the sampled integrators count them).
  const auto first_sample = [T](double t) {
    const double r = t / T;
    const double n = std::round(r);
    return std::abs(r - n) <= 1e-9 * std::max(1.0, r) ? n : std::ceil(r);
  };
  const double last = std::floor(t_end / T + 1e-9);
  for (const SwitchingSegment& s : switching.segments(t_end)) {
    const double k0 = first_sample(s.start);
    const double k1 = std::isfinite(s.end) ? first_sample(s.end) : last + 1.0;  // samples k0 .. k1 - 1
    if (k1 <= k0 || k0 > last) continue;
    if (!out.empty() && out.back().system == s.graph) continue;
    if (out.size() >= static_cast<std::size_t>(kMaxSwitchingIntervals))
      throw UsageError("the switching signal changes graph at more than " + std::to_string(kMaxSwitchingIntervals) +
                       " samples up to t_end");
    out.push_back({k0 * T, s.graph});
  }
  return out;
}

std::unique_ptr<Integrator> make_switched_sampled_integrator(const Scenario& scenario, const NetworkDesign& design,
                                                             const SwitchedLoop& loop, double T,
                                                             std::vector<SwitchedInterval> intervals, bool exact,
                                                             const CvodeOptions& options) {
  std::vector<std::unique_ptr<Integrator>> systems;
  for (std::size_t g = 0; g < loop.graphs.size(); ++g) {
    const Scenario on_graph = scenario_on_graph(scenario, g);
    const ClosedLoopSystem system(on_graph, loop.graphs[g], design, Coordinates::physical);
    if (exact) {
      systems.push_back(make_sampled_integrator(sampled_transition(on_graph, loop.graphs[g], design, system, T),
                                                sampled_hold_generator(system), T));
    } else {
      CvodeOptions o = options;
      if (o.linear_solver == LinearSolverKind::gmres) o.groups = state_groups(system.layout(), loop.graphs[g]);
      systems.push_back(make_sampled_cvode_integrator(on_graph, design, system, T, o));
    }
  }
  return make_switched_integrator(std::move(systems), std::move(intervals));
}

}  // namespace formpursuit
