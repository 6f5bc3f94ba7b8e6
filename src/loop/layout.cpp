#include "formpursuit/loop/layout.hpp"

#include <algorithm>

#include "formpursuit/model/lag.hpp"

namespace formpursuit {

using Eigen::Index;
using Eigen::VectorXd;

std::string_view to_string(Controller controller) { return enum_name(controller); }

std::string_view to_string(Coordinates coords) { return enum_name(coords); }

// ---------------------------------------------------------------------------------------
// Layouts

std::vector<int> state_groups(const StateLayout& layout, const GraphAnalysis& graph) {
  std::vector<int> rank(layout.drones.size(), 0);
  int next = 0;
  for (const auto& component : graph.components)
    for (int i : component) rank[static_cast<std::size_t>(i)] = next++;
  std::vector<int> group(static_cast<std::size_t>(layout.dim), -1);
  auto mark = [&](Eigen::Index offset, Eigen::Index size, int drone) {
    if (offset < 0) return;
    std::fill_n(group.begin() + offset, size, drone);
  };
  for (std::size_t i = 0; i < layout.drones.size(); ++i) {
    const DroneOffsets& o = layout.drones[i];
    const int d = rank[i];
    mark(o.x, 6, d);
    mark(o.eta, 3, d);
    mark(o.theta, layout.v0_dim, d);
    mark(o.z, o.z_dim, d);
    mark(o.h, o.h_dim, d);
    mark(o.a, 3, d);
  }
  return group;
}

StateLayout StateLayout::physical(const Scenario& scenario, const GraphAnalysis& graph,
                                  const NetworkDesign& design) {
  const std::size_t N = scenario.drones.size();
  StateLayout s;
  s.coords = Coordinates::physical;
  s.drones.resize(N);
  s.v0_dim = scenario.target_dim();
  Index off = 0;
  for (auto& d : s.drones) { d.x = off; off += 6; }
  for (auto& d : s.drones) { d.eta = off; off += 3; }
  // theta exists for blind drones only, in GraphAnalysis::blind's (ascending) order.
  for (int b : graph.blind) { s.drones.at(static_cast<std::size_t>(b)).theta = off; off += s.v0_dim; }
  for (std::size_t i = 0; i < N; ++i) {
    s.drones[i].z = off;
    s.drones[i].z_dim = design.drones.at(i).controller_dim();
    off += s.drones[i].z_dim;
  }
  for (std::size_t i = 0; i < N; ++i)
    if (drone_lag(scenario, i) > 0.0) { s.drones[i].a = off; off += 3; }
  append_exosystem_states(s, scenario, off);
  return s;
}

StateLayout StateLayout::error(const Scenario& scenario, const GraphAnalysis& graph,
                               const NetworkDesign& design) {
  const std::size_t N = scenario.drones.size();
  StateLayout s;
  s.coords = Coordinates::error;
  s.drones.resize(N);
  s.v0_dim = scenario.target_dim();
  Index off = 0;
  for (auto& d : s.drones) { d.eta = off; off += 3; }
  for (int b : graph.blind) { s.drones.at(static_cast<std::size_t>(b)).theta = off; off += s.v0_dim; }
  for (std::size_t i = 0; i < N; ++i) {
    auto& d = s.drones[i];
    d.z_dim = design.drones.at(i).controller_dim();
    d.h_dim = scenario.drones[i].formation.order();
    d.x = off;           // delta_bar_i = col(x_bar_i, z_bar_i): contiguous, Abar_ci's order
    d.z = off + 6;
    off += 6 + d.z_dim;
    if (drone_lag(scenario, i) > 0.0) { d.a = off; off += 3; }  // delta_bar_i = col(x_bar, z_bar, a_bar)
  }
  s.dim = off;
  return s;
}

void append_exosystem_states(StateLayout& s, const Scenario& scenario, Index offset) {
  s.v0 = offset;
  offset += s.v0_dim;
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    s.drones[i].h = offset;
    s.drones[i].h_dim = scenario.drones[i].formation.order();
    offset += s.drones[i].h_dim;
  }
  s.dim = offset;
}

Eigen::Vector3d consensus_bias(const GraphAnalysis& graph, const StateLayout& s,
                               const Eigen::Ref<const VectorXd>& x) {
  return consensus_bias(graph, [&](std::size_t i) -> Eigen::Vector3d {
    const auto& o = s.drones[i];
    return x.segment<3>(o.eta) - x.segment<3>(o.x);
  });
}

double Outputs::max_error() const { return e.size() ? e.cwiseAbs().maxCoeff() : 0.0; }
double Outputs::max_input() const { return u.size() ? u.cwiseAbs().maxCoeff() : 0.0; }
}  // namespace formpursuit
