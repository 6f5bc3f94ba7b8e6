#include "formpursuit/loop/switched_loop.hpp"

#include <stdexcept>

#include "formpursuit/loop/layout.hpp"
#include "formpursuit/model/switching.hpp"

namespace formpursuit {

SwitchedLoop assemble_switched_loop(const Scenario& scenario, const NetworkCertificate& reference_certificate,
                                    const ClosedLoopSystem& reference) {
  if (!scenario.switching) throw std::invalid_argument("assemble_switched_loop: the scenario does not switch");
  if (reference.coordinates() != Coordinates::physical || reference.controller() != Controller::robust)
    throw std::invalid_argument("assemble_switched_loop: the reference must be the robust loop in physical coordinates");
  SwitchedLoop loop;
  for (std::size_t g = 0; g < scenario.switching->graphs.size(); ++g) {
    const Scenario on_graph = scenario_on_graph(scenario, g);
    loop.graphs.push_back(analyze_graph(on_graph));
    loop.A.push_back(assemble_physical(on_graph, loop.graphs.back(), reference_certificate.design, reference.layout()));
  }
  loop.certificate = certify_switching(scenario, reference_certificate.design.riccati, reference_certificate.drones);
  return loop;
}

std::vector<SwitchedInterval> switched_intervals(const Switching& switching, double t_end) {
  std::vector<SwitchedInterval> out;
  for (const SwitchingSegment& s : switching.segments(t_end)) out.push_back({s.start, s.graph});
  return out;
}

std::unique_ptr<Integrator> make_switched_loop_integrator(const SwitchedLoop& loop, const StateLayout& layout,
                                                          std::vector<SwitchedInterval> intervals, bool exact,
                                                          const CvodeOptions& options) {
  if (exact) return make_switched_exact_integrator(loop.A, std::move(intervals));
  std::vector<std::unique_ptr<Integrator>> systems;
  for (std::size_t g = 0; g < loop.A.size(); ++g) {
    CvodeOptions o = options;
    if (o.linear_solver == LinearSolverKind::gmres) o.groups = state_groups(layout, loop.graphs[g]);
    systems.push_back(make_cvode_integrator(loop.A[g], o));
  }
  return make_switched_integrator(std::move(systems), std::move(intervals));
}

}  // namespace formpursuit
