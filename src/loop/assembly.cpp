#include "loop/assembly.hpp"

#include "formpursuit/model/exosystem.hpp"

namespace formpursuit::detail {

using Eigen::Index;
using Eigen::MatrixXd;

std::vector<bool> blind_flags(const GraphAnalysis& graph, std::size_t n) {
  std::vector<bool> blind(n, false);
  for (int b : graph.blind) blind.at(static_cast<std::size_t>(b)) = true;
  return blind;
}


void add_network_terms(TripletBuilder& t, const Scenario& scenario, const GraphAnalysis& graph,
                       const MatrixXd& F, const StateLayout& s, const std::vector<bool>& blind) {
  const MatrixXd FPi = F * target_Pi(scenario.target.order);
  const double mu_eta = scenario.gains.mu_eta;
  const double mu_theta = scenario.gains.mu_theta;
  for_each_laplacian_entry(graph, [&](std::size_t i, std::size_t j, double Lij) {
    const auto& oi = s.drones[i];
    const auto& oj = s.drones[j];
    // eq. 10: y_j = eta_j - p_j.
    t.add_identity(oi.eta, oj.eta, 3, -mu_eta * Lij);
    t.add_identity(oi.eta, oj.x, 3, mu_eta * Lij);
    if (!blind[i]) return;
    // eq. 18: y_j = rhat_j, eq. 16 for a seer (eta_j - p_j + Pi v0), Pi theta_j if blind.
    const double c = -mu_theta * Lij;
    if (blind[j]) {
      t.add_block(oi.theta, oj.theta, FPi, c);
    } else {
      t.add_block(oi.theta, oj.eta, F, c);
      t.add_block(oi.theta, oj.x, F, -c);
      t.add_block(oi.theta, s.v0, FPi, c);
    }
  });
}

OutputMatrices assemble_physical_outputs(
    const Scenario& scenario, const GraphAnalysis& graph, const StateLayout& s,
    const std::function<void(TripletBuilder& u, Index row, std::size_t i)>& add_input) {
  const std::size_t N = scenario.drones.size();
  const Index rows = static_cast<Index>(3 * N);
  const std::vector<bool> blind = blind_flags(graph, N);
  const MatrixXd Pi = target_Pi(scenario.target.order);
  TripletBuilder p(rows, s.dim), v(rows, s.dim), u(rows, s.dim), e(rows, s.dim), eta(rows, s.dim),
      rhat(rows, s.dim), r0(3, s.dim);
  for (std::size_t i = 0; i < N; ++i) {
    const auto& o = s.drones[i];
    const Index r = static_cast<Index>(3 * i);
    const Formation& f = scenario.drones[i].formation;
    p.add_identity(r, o.x, 3, 1.0);
    v.add_identity(r, o.x + 3, 3, 1.0);
    add_input(u, r, i);
    e.add_identity(r, o.x, 3, 1.0);
    e.add_block(r, s.v0, Pi, -1.0);
    if (f.order() > 0) e.add_block(r, o.h, f.phi, -1.0);
    eta.add_identity(r, o.eta, 3, 1.0);
    if (blind[i]) {
      rhat.add_block(r, o.theta, Pi);
    } else {
      rhat.add_identity(r, o.eta, 3, 1.0);
      rhat.add_identity(r, o.x, 3, -1.0);
      rhat.add_block(r, s.v0, Pi);
    }
  }
  r0.add_block(0, s.v0, Pi);
  return OutputMatrices{p.build(), v.build(), u.build(), e.build(), eta.build(), rhat.build(), r0.build()};
}

}  // namespace formpursuit::detail
