#include "formpursuit/loop/closed_loop_system.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/design/closed_loop.hpp"
#include "formpursuit/design/lag.hpp"
#include "formpursuit/model/lag.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/exosystem.hpp"
#include "loop/assembly.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

using detail::blind_flags;
using detail::for_each_laplacian_entry;
using detail::TripletBuilder;

double true_damping(const Drone& d) { return d.k_nominal + d.w; }

bool same_matrix(const MatrixXd& a, const MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && (a.array() == b.array()).all();
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Assembly

SparseMatrixCSR assemble_physical(const Scenario& scenario, const GraphAnalysis& graph,
                                 const NetworkDesign& design, const StateLayout& s) {
  const std::size_t N = scenario.drones.size();
  const std::vector<bool> blind = blind_flags(graph, N);
  const int order = scenario.target.order;
  const MatrixXd Ups = target_Ups(order);
  const MatrixXd Pi = target_Pi(order);
  const MatrixXd& F = design.riccati.F;
  const MatrixXd Bd = drone_B();

  TripletBuilder t(s.dim, s.dim);
  for (std::size_t i = 0; i < N; ++i) {
    const auto& o = s.drones[i];
    const DroneDesign& dd = design.drones[i];
    const Formation& f = scenario.drones[i].formation;
    // Drone (eq. 1-2) with the TRUE damping, u_i = K_i z_i.
    t.add_block(o.x, o.x, drone_A(true_damping(scenario.drones[i])));
    if (o.a < 0) {
      t.add_block(o.x, o.z, Bd * dd.K);
    } else {  // inner-loop lag (design/lag.hpp): v_i' = ... + a_i, tau a_i' = K_i z_i - a_i
      const double tau = drone_lag(scenario, i);
      t.add_identity(o.x + 3, o.a, 3, 1.0);
      t.add_block(o.a, o.z, dd.K, 1.0 / tau);
      t.add_identity(o.a, o.a, 3, -1.0 / tau);
    }
    // eta_i' = v_i + ... (network part below).
    t.add_identity(o.eta, o.x + 3, 3, 1.0);
    // theta_i' = Ups theta_i + ... (blind).
    if (blind[i]) t.add_block(o.theta, o.theta, Ups);
    // z_i' = Gc z_i + Gin ehat_i (eq. 29), ehat_i of eq. 22.
    t.add_block(o.z, o.z, dd.Gc);
    if (blind[i]) {  // ehat_i = eta_i - Pi theta_i - phi_i h_i
      t.add_block(o.z, o.eta, dd.Gin);
      t.add_block(o.z, o.theta, dd.Gin * Pi, -1.0);
    } else {         // ehat_i = e_i = p_i - Pi v0 - phi_i h_i
      t.add_block(o.z, o.x, dd.Gin);
      t.add_block(o.z, s.v0, dd.Gin * Pi, -1.0);
    }
    if (f.order() > 0) {
      t.add_block(o.z, o.h, dd.Gin * f.phi, -1.0);
      t.add_block(o.h, o.h, f.Phi);  // h_i' = Phi_i h_i
    }
  }
  t.add_block(s.v0, s.v0, Ups);  // v0' = Ups v0

  detail::add_network_terms(t, scenario, graph, F, s, blind);
  return t.build();
}

SparseMatrixCSR assemble_error(const Scenario& scenario, const GraphAnalysis& graph,
                              const NetworkDesign& design, const StateLayout& s) {
  const std::size_t N = scenario.drones.size();
  const std::vector<bool> blind = blind_flags(graph, N);
  const int order = scenario.target.order;
  const MatrixXd Ups = target_Ups(order);
  const MatrixXd Pi = target_Pi(order);
  const MatrixXd& F = design.riccati.F;
  const MatrixXd FPi = F * Pi;
  const double mu_eta = scenario.gains.mu_eta;
  const double mu_theta = scenario.gains.mu_theta;

  TripletBuilder t(s.dim, s.dim);
  for (std::size_t i = 0; i < N; ++i) {
    const auto& o = s.drones[i];
    const DroneDesign& dd = design.drones[i];
    const Drone& drone = scenario.drones[i];
    // delta_bar_i' = Abar_ci delta_bar_i (+ the blind coupling below).
    t.add_block(o.x, o.x, Abar_c_lag(dd, drone.k_nominal, drone.w, drone_lag(scenario, i)));  // col(x, z[, a])
    if (blind[i]) {
      t.add_block(o.theta, o.theta, Ups);
      // [0; Gin] (eta_tilde_i - Pi theta_tilde_i): the estimators' errors drive z_bar_i.
      t.add_block(o.z, o.eta, dd.Gin);
      t.add_block(o.z, o.theta, dd.Gin * Pi, -1.0);
    }
  }
  for_each_laplacian_entry(graph, [&](std::size_t i, std::size_t j, double Lij) {
    const auto& oi = s.drones[i];
    const auto& oj = s.drones[j];
    t.add_identity(oi.eta, oj.eta, 3, -mu_eta * Lij);  // -mu_eta (L kron I3)
    if (!blind[i]) return;
    if (blind[j])
      t.add_block(oi.theta, oj.theta, FPi, -mu_theta * Lij);  // -mu_theta L1 kron F Pi
    else
      t.add_block(oi.theta, oj.eta, F, -mu_theta * Lij);      // -mu_theta (L2 kron F) eta_tilde_S
  });
  return t.build();
}

OutputMatrices assemble_outputs(const Scenario& scenario, const GraphAnalysis& graph,
                                const NetworkDesign& design, const StateLayout& s) {
  return detail::assemble_physical_outputs(scenario, graph, s, [&](TripletBuilder& u, Index row, std::size_t i) {
    u.add_block(row, s.drones[i].z, design.drones[i].K);  // u_i = K_i z_i
  });
}

VectorXd initial_physical_state(const Scenario& scenario, const NetworkDesign& design,
                                const StateLayout& s) {
  VectorXd x = VectorXd::Zero(s.dim);
  for (std::size_t i = 0; i < scenario.drones.size(); ++i) {
    const Drone& d = scenario.drones[i];
    const auto& o = s.drones[i];
    x.segment<3>(o.x) = d.p0;
    x.segment<3>(o.x + 3) = d.v0;
    x.segment(o.eta, 3) = scenario.eta.value(i, 3);
    if (o.theta >= 0) x.segment(o.theta, s.v0_dim) = scenario.theta.value(i, s.v0_dim);
    if (o.z_dim > 0) x.segment(o.z, o.z_dim) = scenario.z.value(i, design.drones[i].controller_dim());
    if (o.h_dim > 0) x.segment(o.h, o.h_dim) = d.formation.h0;
  }
  x.segment(s.v0, s.v0_dim) = scenario.target.state0;
  return x;
}


// ---------------------------------------------------------------------------------------
// Error coordinates

ErrorCoordinateMap::ErrorCoordinateMap(const Scenario& scenario, const GraphAnalysis& graph,
                                       const NetworkDesign& design,
                                       const Eigen::Vector3d& consensus_bias)
    : target_(scenario.target),
      physical_(StateLayout::physical(scenario, graph, design)),
      error_(StateLayout::error(scenario, graph, design)),
      bias_(consensus_bias) {
  const std::size_t N = scenario.drones.size();
  formations_.reserve(N);
  X_.reserve(N);
  Z_.reserve(N);
  for (std::size_t i = 0; i < N; ++i) {
    const Drone& d = scenario.drones[i];
    formations_.push_back(d.formation);
    RegulatorSolution reg = solve_regulator(design.drones[i], d.k_nominal, d.w, drone_lag(scenario, i));
    if (!reg.solvable) {
      std::ostringstream msg;
      msg << d.json_path() << ": error coordinates need the regulator equations (model.md eq. 33) "
          << "to be solvable, but sigma(Abar_ci(w = " << d.w << ")) meets sigma(Ups_i); "
          << "use --coords physical";
      throw NumericalError(msg.str());
    }
    X_.push_back(std::move(reg.X));
    Z_.push_back(std::move(reg.Z));
    Xa_.push_back(std::move(reg.Xa));
    // Group drones whose Phi is identical (the common case: one formation law for all).
    bool grouped = false;
    for (auto& g : phi_groups_)
      if (same_matrix(formations_[g.front()].Phi, d.formation.Phi)) { g.push_back(i); grouped = true; break; }
    if (!grouped) phi_groups_.push_back({i});
  }
}

VectorXd ErrorCoordinateMap::to_error(const Eigen::Ref<const VectorXd>& x) const {
  const auto& P = physical_;
  const auto& E = error_;
  VectorXd xi(E.dim);
  const VectorXd v0 = x.segment(P.v0, P.v0_dim);
  VectorXd vhat0 = v0;
  vhat0.head<3>() += bias_;
  for (std::size_t i = 0; i < P.drones.size(); ++i) {
    const auto& op = P.drones[i];
    const auto& oe = E.drones[i];
    const VectorXd varpi = stack_virtual_leader(x.segment(op.h, op.h_dim), v0);
    xi.segment<3>(oe.eta) = x.segment<3>(op.eta) - x.segment<3>(op.x) - bias_;
    if (oe.theta >= 0) xi.segment(oe.theta, P.v0_dim) = x.segment(op.theta, P.v0_dim) - vhat0;
    xi.segment(oe.x, 6) = x.segment(op.x, 6) - X_[i] * varpi;
    xi.segment(oe.z, oe.z_dim) = x.segment(op.z, op.z_dim) - Z_[i] * varpi;
    if (oe.a >= 0) xi.segment<3>(oe.a) = x.segment<3>(op.a) - Xa_[i] * varpi;
  }
  return xi;
}

void ErrorCoordinateMap::write_exosystem(double t, Eigen::Ref<VectorXd> x) const {
  const auto& P = physical_;
  x.segment(P.v0, P.v0_dim) = target_state(target_, t);
  for (const auto& group : phi_groups_) {
    const MatrixXd& Phi = formations_[group.front()].Phi;
    if (Phi.rows() == 0) continue;
    const MatrixXd E = (Phi * t).exp();  // exact propagation, no accumulated stepping error
    for (std::size_t i : group) x.segment(P.drones[i].h, P.drones[i].h_dim) = E * formations_[i].h0;
  }
}

VectorXd ErrorCoordinateMap::to_physical(const Eigen::Ref<const VectorXd>& xi, double t) const {
  const auto& P = physical_;
  const auto& E = error_;
  VectorXd x(P.dim);
  write_exosystem(t, x);
  const VectorXd v0 = x.segment(P.v0, P.v0_dim);
  VectorXd vhat0 = v0;
  vhat0.head<3>() += bias_;
  for (std::size_t i = 0; i < P.drones.size(); ++i) {
    const auto& op = P.drones[i];
    const auto& oe = E.drones[i];
    const VectorXd varpi = stack_virtual_leader(x.segment(op.h, op.h_dim), v0);
    x.segment(op.x, 6) = xi.segment(oe.x, 6) + X_[i] * varpi;
    x.segment(op.z, op.z_dim) = xi.segment(oe.z, oe.z_dim) + Z_[i] * varpi;
    if (op.a >= 0) x.segment<3>(op.a) = xi.segment<3>(oe.a) + Xa_[i] * varpi;
    x.segment<3>(op.eta) = xi.segment<3>(oe.eta) + x.segment<3>(op.x) + bias_;
    if (op.theta >= 0) x.segment(op.theta, P.v0_dim) = xi.segment(oe.theta, P.v0_dim) + vhat0;
  }
  return x;
}

// ---------------------------------------------------------------------------------------
// ClosedLoopSystem

LoopAssembly robust_loop_assembly(const Scenario& scenario, const GraphAnalysis& graph, const NetworkDesign& design,
                                  Coordinates coords) {
  LoopAssembly a;
  a.controller = Controller::robust;
  a.physical_layout = StateLayout::physical(scenario, graph, design);
  a.outputs = assemble_outputs(scenario, graph, design, a.physical_layout);
  a.x0_physical = formpursuit::initial_physical_state(scenario, design, a.physical_layout);
  if (coords == Coordinates::physical) {
    a.layout = a.physical_layout;
    a.A = assemble_physical(scenario, graph, design, a.layout);
  } else {
    a.layout = StateLayout::error(scenario, graph, design);
    a.A = assemble_error(scenario, graph, design, a.layout);
  }
  return a;
}

ClosedLoopSystem::ClosedLoopSystem(const Scenario& scenario, const GraphAnalysis& graph,
                                   const NetworkDesign& design, Coordinates coords)
    : ClosedLoopSystem(scenario, graph, design, robust_loop_assembly(scenario, graph, design, coords)) {}

ClosedLoopSystem::ClosedLoopSystem(const Scenario& scenario, const GraphAnalysis& graph,
                                   const NetworkDesign& design, LoopAssembly assembly)
    : ClosedLoopSystem(std::make_shared<const Scenario>(scenario), std::make_shared<const GraphAnalysis>(graph),
                       std::make_shared<const NetworkDesign>(design), std::move(assembly)) {}

namespace {

/// The stages of a loop, checked before anything is assembled from them.
/// @throws std::invalid_argument for a null stage.
template <class T>
const T& closed_loop_stage(const std::shared_ptr<const T>& stage) {
  if (!stage) throw std::invalid_argument("ClosedLoopSystem: a null scenario, graph or design");
  return *stage;
}

}  // namespace

ClosedLoopSystem::ClosedLoopSystem(std::shared_ptr<const Scenario> scenario, std::shared_ptr<const GraphAnalysis> graph,
                                   std::shared_ptr<const NetworkDesign> design, Coordinates coords)
    : ClosedLoopSystem(scenario, graph, design,
                       robust_loop_assembly(closed_loop_stage(scenario), closed_loop_stage(graph),
                                            closed_loop_stage(design), coords)) {}

ClosedLoopSystem::ClosedLoopSystem(std::shared_ptr<const Scenario> scenario, std::shared_ptr<const GraphAnalysis> graph,
                                   std::shared_ptr<const NetworkDesign> design, LoopAssembly assembly)
    : scenario_(std::move(scenario)),
      graph_(std::move(graph)),
      design_(std::move(design)),
      layout_(std::move(assembly.layout)),
      physical_layout_(std::move(assembly.physical_layout)),
      A_(std::move(assembly.A)),
      outputs_(std::move(assembly.outputs)),
      x0_physical_(std::move(assembly.x0_physical)),
      controller_(assembly.controller) {
  const Scenario& sc = closed_loop_stage(scenario_);
  const GraphAnalysis& g = closed_loop_stage(graph_);
  const NetworkDesign& d = closed_loop_stage(design_);
  if (d.drones.size() != sc.drones.size() || g.n != static_cast<int>(sc.drones.size()))
    throw std::invalid_argument("ClosedLoopSystem: scenario, graph and design disagree on the number of drones");
  bias_ = formpursuit::consensus_bias(g, physical_layout_, x0_physical_);
  // Built now, so a singular regulator equation is reported when the loop is made.
  if (coordinates() == Coordinates::error) map_.emplace(sc, g, d, bias_);
}

const SparseMatrixCSR& ClosedLoopSystem::physical_A() const {
  if (coordinates() == Coordinates::physical) return A_;
  if (!physical_A_) physical_A_ = assemble_physical(*scenario_, *graph_, *design_, physical_layout_);
  return *physical_A_;
}

const ErrorCoordinateMap& ClosedLoopSystem::error_map() const {
  if (controller_ == Controller::feedforward)
    throw UsageError("the feedforward baseline has no error coordinates (model.md section 6 is the IMC loop's)");
  if (!map_) map_.emplace(*scenario_, *graph_, *design_, bias_);
  return *map_;
}

VectorXd ClosedLoopSystem::initial_state() const {
  if (coordinates() == Coordinates::physical) return x0_physical_;
  return error_map().to_error(x0_physical_);
}

VectorXd ClosedLoopSystem::to_physical(const Eigen::Ref<const VectorXd>& state, double t) const {
  if (coordinates() == Coordinates::physical) return state;
  return error_map().to_physical(state, t);
}

Outputs ClosedLoopSystem::outputs(const Eigen::Ref<const VectorXd>& state, double t) const {
  const VectorXd x = to_physical(state, t);
  Outputs out;
  out.p = outputs_.p * x;
  out.v = outputs_.v * x;
  out.u = outputs_.u * x;
  out.eta = outputs_.eta * x;
  out.rhat = outputs_.rhat * x;
  out.r0 = outputs_.r0 * x;
  if (coordinates() == Coordinates::physical) {
    out.e = outputs_.e * x;
  } else {
    // e_i = C_i x_bar_i: the error state holds the tracking error itself, free of the
    // cancellation p_i - r0 - r_fi between numbers of size |p| that reconstruction incurs.
    out.e.resize(static_cast<Index>(3 * layout_.drones.size()));
    for (std::size_t i = 0; i < layout_.drones.size(); ++i)
      out.e.segment<3>(static_cast<Index>(3 * i)) = state.segment<3>(layout_.drones[i].x);
  }
  return out;
}

}  // namespace formpursuit
