#include "formpursuit/loop/feedforward.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <limits>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/exosystem.hpp"
#include "formpursuit/numerics/spectral.hpp"
#include "formpursuit/numerics/sylvester.hpp"
#include "formpursuit/ode/integrate.hpp"
#include "loop/assembly.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

using detail::blind_flags;
using Triplets = detail::TripletBuilder;

/// The u_i row of drone i: Kx_p eta_i + Kx_v v_i + M_h h_i + M_theta theta_i.
void add_feedforward_input(Triplets& t, Index row, const DroneOffsets& o, const FeedforwardGains& g,
                           const Eigen::Ref<const MatrixXd>& left) {
  const MatrixXd M = left * g.M();
  const MatrixXd Kx = left * g.Kx;
  t.add_block(row, o.eta, Kx.leftCols(3));
  t.add_block(row, o.x + 3, Kx.rightCols(3));
  if (o.h_dim > 0) t.add_block(row, o.h, M.leftCols(o.h_dim));
  t.add_block(row, o.theta, M.rightCols(M.cols() - o.h_dim));
}

}  // namespace

FeedforwardGains design_feedforward(const DroneDesign& design, double k_nominal) {
  FeedforwardGains g;
  g.Kx = MatrixXd::Zero(3, 6);
  const MatrixXd a = (MatrixXd(2, 2) << 0.0, 1.0, 0.0, -k_nominal).finished();
  const VectorXd b = (VectorXd(2) << 0.0, 1.0).finished();
  for (int axis = 0; axis < 3; ++axis) {
    const PoleList& all = design.controller_poles[static_cast<std::size_t>(axis)];
    if (all.size() < 2) throw DesignError("feedforward baseline: axis needs two controller poles");
    const PoleList two(all.begin(), all.begin() + 2);
    if (two[0].imag() != 0.0 && std::abs(two[0] - std::conj(two[1])) > 1e-12 * std::abs(two[0]))
      throw DesignError("feedforward baseline (drone " + std::to_string(design.id) +
                        "): the first two controller poles of an axis must be real or a conjugate pair");
    const Eigen::RowVectorXd k = place_single_input(a, b, two);
    g.Kx(axis, axis) = k(0);
    g.Kx(axis, 3 + axis) = k(1);
  }
  const MatrixXd& U = design.leader.Ups_i;
  const MatrixXd& P = design.leader.Pi_i;
  g.Xo.resize(6, U.cols());
  g.Xo << P, P * U;
  g.Uo = P * U * U + k_nominal * P * U;
  return g;
}

StateLayout feedforward_layout(const Scenario& scenario, const GraphAnalysis&, const NetworkDesign&) {
  const std::size_t N = scenario.drones.size();
  StateLayout s;
  s.coords = Coordinates::physical;
  s.drones.resize(N);
  s.v0_dim = scenario.target_dim();
  Index off = 0;
  for (auto& d : s.drones) { d.x = off; off += 6; }
  for (auto& d : s.drones) { d.eta = off; off += 3; }
  for (auto& d : s.drones) { d.theta = off; off += s.v0_dim; }
  for (auto& d : s.drones) { d.z = off; d.z_dim = 0; }
  append_exosystem_states(s, scenario, off);
  return s;
}

SparseMatrixCSR assemble_feedforward(const Scenario& scenario, const GraphAnalysis& graph,
                                    const NetworkDesign& design, const StateLayout& s) {
  const std::size_t N = scenario.drones.size();
  const std::vector<bool> blind = blind_flags(graph, N);
  const MatrixXd Ups = target_Ups(scenario.target.order);
  const MatrixXd Pi = target_Pi(scenario.target.order);
  const MatrixXd& F = design.riccati.F;
  const MatrixXd FPi = F * Pi;
  const double mu_theta = scenario.gains.mu_theta;
  const MatrixXd Bd = drone_B();

  Triplets t(s.dim, s.dim);
  for (std::size_t i = 0; i < N; ++i) {
    const auto& o = s.drones[i];
    const Drone& d = scenario.drones[i];
    const FeedforwardGains g = design_feedforward(design.drones[i], d.k_nominal);
    t.add_block(o.x, o.x, drone_A(d.k_nominal + d.w));  // true damping
    add_feedforward_input(t, o.x, o, g, Bd);             // + B u_i
    t.add_identity(o.eta, o.x + 3, 3, 1.0);              // eta_i' = v_i + ...
    t.add_block(o.theta, o.theta, Ups);
    if (!blind[i]) {  // seer: + mu_theta F (eta_i - p_i + Pi v0 - Pi theta_i)
      t.add_block(o.theta, o.eta, F, mu_theta);
      t.add_block(o.theta, o.x, F, -mu_theta);
      t.add_block(o.theta, s.v0, FPi, mu_theta);
      t.add_block(o.theta, o.theta, FPi, -mu_theta);
    }
    if (o.h_dim > 0) t.add_block(o.h, o.h, d.formation.Phi);
  }
  t.add_block(s.v0, s.v0, Ups);
  detail::add_network_terms(t, scenario, graph, F, s, blind);
  return t.build();
}

OutputMatrices assemble_feedforward_outputs(const Scenario& scenario, const GraphAnalysis& graph,
                                            const NetworkDesign& design, const StateLayout& s) {
  const MatrixXd I3 = MatrixXd::Identity(3, 3);
  return detail::assemble_physical_outputs(scenario, graph, s, [&](Triplets& u, Index row, std::size_t i) {
    const FeedforwardGains g = design_feedforward(design.drones[i], scenario.drones[i].k_nominal);
    add_feedforward_input(u, row, s.drones[i], g, I3);
  });
}

LoopAssembly feedforward_loop_assembly(const Scenario& scenario, const GraphAnalysis& graph,
                                       const NetworkDesign& design) {
  LoopAssembly a;
  a.controller = Controller::feedforward;
  a.layout = feedforward_layout(scenario, graph, design);
  a.physical_layout = a.layout;
  a.outputs = assemble_feedforward_outputs(scenario, graph, design, a.layout);
  a.A = assemble_feedforward(scenario, graph, design, a.layout);
  a.x0_physical = initial_physical_state(scenario, design, a.layout);
  return a;
}

double feedforward_abscissa(const Scenario& scenario, const NetworkCertificate& cert) {
  double a = cert.consensus_abscissa;
  if (!cert.graph.blind.empty()) a = std::max(a, cert.theta_error_abscissa);
  const MatrixXd Ups = target_Ups(scenario.target.order);
  const MatrixXd Pi = target_Pi(scenario.target.order);
  if (!cert.graph.seers.empty())
    a = std::max(a, matrix_abscissa(Ups - scenario.gains.mu_theta * cert.design.riccati.F * Pi));
  for (std::size_t i = 0; i < scenario.drones.size(); ++i) {
    const Drone& d = scenario.drones[i];
    const FeedforwardGains g = design_feedforward(cert.design.drones[i], d.k_nominal);
    a = std::max(a, matrix_abscissa(drone_A(d.k_nominal + d.w) + drone_B() * g.Kx));
  }
  return a;
}

std::vector<FeedforwardSteadyError> feedforward_steady_errors(const Scenario& scenario, const NetworkDesign& design) {
  std::vector<FeedforwardSteadyError> out;
  const std::vector<double> times = output_times(scenario.simulation.t_end, scenario.simulation.dt);
  for (std::size_t i = 0; i < scenario.drones.size(); ++i) {
    const Drone& d = scenario.drones[i];
    const DroneDesign& dd = design.drones[i];
    const FeedforwardGains g = design_feedforward(dd, d.k_nominal);
    const MatrixXd Acl = drone_A(d.k_nominal + d.w) + drone_B() * g.Kx;
    const MatrixXd& U = dd.leader.Ups_i;
    // Acl X - X U = -B M, small (6 x d): the Kronecker solve these digits were reported with.
    const MatrixXd R = -drone_B() * g.M();
    SylvesterSolution sol = solve_sylvester(Acl, U, R, SylvesterMethod::kronecker);
    FeedforwardSteadyError r;
    r.id = d.id;
    r.X = std::move(sol.S);
    r.residual = sol.residual;
    r.E = drone_C() * r.X - dd.leader.Pi_i;
    for (double t : times)
      r.amplitude = std::max(r.amplitude, (r.E * virtual_leader_state(scenario, i, t)).lpNorm<Eigen::Infinity>());
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace formpursuit
