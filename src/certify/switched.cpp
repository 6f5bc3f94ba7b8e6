#include "formpursuit/certify/switched.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/numerics/spectral.hpp"

namespace formpursuit {
namespace {

const Switching& periodic_switching(const Scenario& scenario, const char* who) {
  if (!scenario.switching || !scenario.switching->periodic())
    throw std::invalid_argument(std::string(who) + ": the scenario has no periodic switching schedule");
  return *scenario.switching;
}

/// ln(rho) / P; -inf for rho = 0 (an exactly nilpotent monodromy).
double rate(double rho, double P) { return rho > 0.0 ? std::log(rho) / P : -std::numeric_limits<double>::infinity(); }

}  // namespace

GraphAssumptions graph_assumptions(const Scenario& scenario, const std::string& name) {
  const GraphAnalysis g = analyze_graph(scenario);
  GraphAssumptions a;
  a.name = name;
  a.spanning_tree = g.spanning_tree;
  a.source_components = g.source_components;
  a.blind_reachable = g.blind_reachable;
  a.unreachable = g.unreachable;
  return a;
}

Eigen::MatrixXd eta_monodromy(const Scenario& scenario) {
  const Switching& sw = periodic_switching(scenario, "eta_monodromy");
  const auto n = static_cast<Eigen::Index>(scenario.drones.size());
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(n, n);
  for (const PeriodInterval& iv : sw.period_intervals()) {
    const Eigen::MatrixXd L(analyze_graph(scenario_on_graph(scenario, iv.graph)).L);
    const Eigen::MatrixXd step = (-scenario.gains.mu_eta * iv.duration * L).exp();
    M = step * M;  // later intervals act last: M = E_r ... E_1
  }
  return M;
}

Eigen::MatrixXd theta_monodromy(const Scenario& scenario, const RiccatiSolution& riccati) {
  const Switching& sw = periodic_switching(scenario, "theta_monodromy");
  const int q = scenario.target.order + 1;  // per-axis target dimension n + 1
  // Theta = theta kron I3 in the derivative-major layout: theta(i, j) = Theta(3 i, 3 j), and
  // f pi has the column f = theta pi^T = theta(:, 0) first, zeros elsewhere.
  Eigen::MatrixXd fpi = Eigen::MatrixXd::Zero(q, q);
  for (int i = 0; i < q; ++i) fpi(i, 0) = riccati.Theta(3 * i, 0);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(q, q);
  for (int i = 0; i + 1 < q; ++i) J(i, i + 1) = 1.0;
  Eigen::Index blind = 0;
  for (const Drone& d : scenario.drones) blind += d.sees_target ? 0 : 1;
  const Eigen::Index dim = blind * q;
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(dim, dim);
  if (dim == 0) return M;
  const double mu = scenario.gains.mu_theta;
  for (const PeriodInterval& iv : sw.period_intervals()) {
    const Eigen::MatrixXd L1(analyze_graph(scenario_on_graph(scenario, iv.graph)).L1);
    Eigen::MatrixXd E = Eigen::MatrixXd::Zero(dim, dim);
    for (Eigen::Index a = 0; a < blind; ++a) {
      E.block(a * q, a * q, q, q) += J;
      for (Eigen::Index b = 0; b < blind; ++b)
        if (L1(a, b) != 0.0) E.block(a * q, b * q, q, q) -= mu * L1(a, b) * fpi;
    }
    const Eigen::MatrixXd step = (E * iv.duration).exp();
    M = step * M;
  }
  return M;
}

SwitchedCertificate certify_switching(const Scenario& scenario, const RiccatiSolution& riccati,
                                      const std::vector<DroneCertificate>& drones) {
  if (!scenario.switching) throw std::invalid_argument("certify_switching: the scenario does not switch");
  const Switching& sw = *scenario.switching;
  SwitchedCertificate c;
  c.signal = sw.describe();
  c.random = sw.is_random();
  for (std::size_t g = 0; g < sw.graphs.size(); ++g)
    c.graphs.push_back(graph_assumptions(scenario_on_graph(scenario, g), sw.graphs[g].name));
  std::vector<std::size_t> joint;
  if (sw.periodic())
    for (const PeriodInterval& iv : sw.period_intervals()) joint.push_back(iv.graph);
  else
    joint = sw.used_graphs();
  c.joint = graph_assumptions(scenario_with_edges(scenario, union_edges(sw, joint)), "union");
  if (sw.is_random()) return c;
  if (!sw.periodic()) {
    // A finite schedule: the last graph holds for ever, so eta_c* = nu_last^T eta_bar(t_last),
    // eta_bar(t_last) = M eta_bar(0) per axis (row-stochastic products act on each axis alike).
    const GraphAnalysis last = analyze_graph(scenario_on_graph(scenario, sw.schedule.back().graph));
    if (!last.spanning_tree) return c;
    const auto n = static_cast<Eigen::Index>(scenario.drones.size());
    Eigen::MatrixXd M = Eigen::MatrixXd::Identity(n, n);
    for (std::size_t k = 0; k + 1 < sw.schedule.size(); ++k) {
      const Eigen::MatrixXd L(analyze_graph(scenario_on_graph(scenario, sw.schedule[k].graph)).L);
      const Eigen::MatrixXd step = (-scenario.gains.mu_eta * (sw.schedule[k + 1].t - sw.schedule[k].t) * L).exp();
      M = step * M;
    }
    const Eigen::VectorXd w = M.transpose() * last.nu;
    Eigen::Vector3d bias = Eigen::Vector3d::Zero();
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto idx = static_cast<std::size_t>(i);
      bias += w(i) * (scenario.eta.value(idx, 3) - scenario.drones[idx].p0);
    }
    c.consensus_bias = bias;
    return c;
  }

  PeriodicCertificate p;
  p.period = *sw.period;
  p.intervals = sw.period_intervals();
  p.drones_hurwitz = std::all_of(drones.begin(), drones.end(), [](const DroneCertificate& d) { return d.robust(); });
  // M_eta is row-stochastic with positive diagonal; its graph contains the union's arcs, so
  // the eigenvalue 1 is simple exactly when the union has a spanning tree (Assumption 1).
  p.eigenvalue_one_simple = c.joint.spanning_tree;
  const Eigen::MatrixXd M_eta = eta_monodromy(scenario);
  const auto eig = sorted_eigenvalues(M_eta);
  if (p.eigenvalue_one_simple) {
    // Drop the one eigenvalue closest to 1 (it is 1 to rounding); the others' largest modulus.
    std::size_t one = 0;
    for (std::size_t k = 1; k < eig.size(); ++k)
      if (std::abs(eig[k] - 1.0) < std::abs(eig[one] - 1.0)) one = k;
    p.rho_eta = 0.0;
    for (std::size_t k = 0; k < eig.size(); ++k)
      if (k != one) p.rho_eta = std::max(p.rho_eta, std::abs(eig[k]));
    // nu_M: (M^T - I) nu = 0 with 1^T nu = 1, the rank-one deficiency closed by the sum row.
    const auto n = M_eta.rows();
    Eigen::MatrixXd A(n + 1, n);
    A.topRows(n) = M_eta.transpose() - Eigen::MatrixXd::Identity(n, n);
    A.row(n).setOnes();
    Eigen::VectorXd b = Eigen::VectorXd::Zero(n + 1);
    b(n) = 1.0;
    p.nu = A.colPivHouseholderQr().solve(b);
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto idx = static_cast<std::size_t>(i);
      const Eigen::Vector3d eta_bar = scenario.eta.value(idx, 3) - scenario.drones[idx].p0;
      p.consensus_bias += p.nu(i) * eta_bar;
    }
  } else {
    p.rho_eta = 1.0;  // the eigenvalue 1 is repeated: no consensus
  }
  p.rho_theta = spectral_radius(theta_monodromy(scenario, riccati));
  // A blind drone no seer ever reaches keeps theta_tilde' = J theta_tilde (eigenvalue 1).
  if (!c.joint.blind_reachable) p.rho_theta = std::max(p.rho_theta, 1.0);
  p.rate_eta = rate(p.rho_eta, p.period);
  p.rate_theta = rate(p.rho_theta, p.period);
  if (p.eigenvalue_one_simple) c.consensus_bias = p.consensus_bias;
  c.periodic = std::move(p);
  return c;
}

}  // namespace formpursuit
