#include "formpursuit/loop/saturation.hpp"

#include <cmath>
#include <stdexcept>

#include "formpursuit/design/pole_placement.hpp"

namespace formpursuit {

std::vector<double> drone_input_limits(const Scenario& scenario, std::optional<double> override_u_max) {
  std::vector<double> out;
  out.reserve(scenario.drones.size());
  for (const Drone& d : scenario.drones) out.push_back(override_u_max ? *override_u_max : d.u_max.value_or(scenario.limits.u_max));
  return out;
}

bool any_input_limit(const std::vector<double>& limits) {
  for (double u : limits)
    if (std::isfinite(u)) return true;
  return false;
}

namespace {

/// The indices of axis a's states in z_i = col(z_i1 (p, v layout), z_i2 (axis by axis, m each)).
std::vector<Eigen::Index> axis_states(Eigen::Index a, Eigen::Index m) {
  std::vector<Eigen::Index> idx{a, 3 + a};
  for (Eigen::Index j = 0; j < m; ++j) idx.push_back(6 + a * m + j);
  return idx;
}

}  // namespace

Eigen::MatrixXd anti_windup_gain(const DroneDesign& d) {
  const Eigen::Index n = d.Gc.rows(), m = (n - 6) / 3;
  Eigen::MatrixXd Lambda = Eigen::MatrixXd::Zero(n, 3);
  for (Eigen::Index a = 0; a < 3; ++a) {
    const std::vector<Eigen::Index> idx = axis_states(a, m);
    const Eigen::MatrixXd Gc = d.Gc(idx, idx);
    const Eigen::VectorXd k = d.K(a, idx).transpose();
    // The dual placement: eig(Gc^T + k r) = poles gives eig(Gc - Lambda k^T) with Lambda = -r^T.
    const Eigen::RowVectorXd r = place_single_input(Gc.transpose(), k, d.controller_poles[static_cast<std::size_t>(a)]);
    for (std::size_t j = 0; j < idx.size(); ++j) Lambda(idx[j], a) = -r(static_cast<Eigen::Index>(j));
  }
  return Lambda;
}

std::vector<SaturationChannel> saturation_channels(const ClosedLoopSystem& system, const NetworkDesign& design,
                                                   const std::vector<double>& limits, AntiWindup scheme) {
  if (system.coordinates() != Coordinates::physical)
    throw std::invalid_argument("saturation_channels: the physical loop is needed");
  const StateLayout& s = system.layout();
  if (limits.size() != s.drones.size()) throw std::invalid_argument("saturation_channels: one limit per drone is needed");
  const SparseMatrixCSR& U = system.physical_outputs().u;
  std::vector<SaturationChannel> channels;
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    if (!(limits[i] > 0.0)) throw std::invalid_argument("saturation_channels: limits must be positive");
    if (!std::isfinite(limits[i])) continue;
    const DroneOffsets& o = s.drones[i];
    if (scheme == AntiWindup::observer && (o.z_dim < 6 || system.controller() != Controller::robust))
      throw std::invalid_argument("saturation_channels: observer anti-windup needs the robust law's z_i");
    const Eigen::MatrixXd Lambda = scheme == AntiWindup::observer ? anti_windup_gain(design.drones.at(i)) : Eigen::MatrixXd();
    for (Eigen::Index a = 0; a < 3; ++a) {
      SaturationChannel c;
      c.limit = limits[i];
      for (SparseMatrixCSR::InnerIterator it(U, static_cast<Eigen::Index>(3 * i) + a); it; ++it)
        if (it.value() != 0.0) c.gain.emplace_back(it.col(), it.value());
      if (o.a < 0)
        c.input.emplace_back(o.x + 3 + a, 1.0);  // v_ia' gets sat(u) - u
      else  // with a lag its input is sat(u): a_ia' gets (sat(u) - u) / tau, 1 / tau = -A(a_ia, a_ia)
        c.input.emplace_back(o.a + a, -system.A().coeff(o.a + a, o.a + a));
      if (scheme == AntiWindup::observer)  // and z_i, through Lambda_ia
        for (Eigen::Index j = 0; j < Lambda.rows(); ++j)
          if (Lambda(j, a) != 0.0) c.input.emplace_back(o.z + j, Lambda(j, a));
      channels.push_back(std::move(c));
    }
  }
  return channels;
}

SaturatedLinearSystem saturated_system(const ClosedLoopSystem& system, const NetworkDesign& design,
                                       const std::vector<double>& limits, AntiWindup scheme) {
  SaturatedLinearSystem out;
  out.channels = saturation_channels(system, design, limits, scheme);
  out.A = system.A();
  return out;
}

void SaturationTracker::add(double t, const Eigen::Ref<const Eigen::VectorXd>& u) {
  ++count_;
  for (std::size_t i = 0; i < limits_.size(); ++i)
    for (Eigen::Index a = 0; a < 3; ++a)
      if (std::abs(u(static_cast<Eigen::Index>(3 * i) + a)) >= limits_[i]) {
        ++saturated_;
        last_ = t;
        return;
      }
}

}  // namespace formpursuit
