#include "formpursuit/loop/sampled_saturation.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <stdexcept>

#include "formpursuit/loop/saturation.hpp"

namespace formpursuit {

Eigen::MatrixXd sampled_anti_windup_gain(const DroneDesign& design, double T) {
  if (!(T > 0.0) || !std::isfinite(T)) throw std::invalid_argument("sampled_anti_windup_gain: T must be positive");
  const Eigen::MatrixXd Lambda = anti_windup_gain(design);
  const Eigen::Index n = design.Gc.rows(), m = Lambda.cols();
  // Augmented-matrix ZOH (Gc is singular: the internal model's modes at 0, so no inversion).
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = design.Gc * T;
  M.topRightCorner(n, m) = Lambda * T;
  const Eigen::MatrixXd E = M.exp();
  return E.topRightCorner(n, m);
}

std::vector<SaturationChannel> sampled_saturation_channels(const ClosedLoopSystem& system, const NetworkDesign& design,
                                                           const std::vector<double>& limits, AntiWindup scheme,
                                                           double T) {
  if (!(T > 0.0) || !std::isfinite(T)) throw std::invalid_argument("sampled_saturation_channels: T must be positive");
  // The flow part (gain u_ia, input v_ia or a_ia) is the continuous law's; z_i's entries of the
  // continuous scheme would act inside the period, where z_i is held: they are the jumps below.
  std::vector<SaturationChannel> channels = saturation_channels(system, design, limits, AntiWindup::none);
  if (scheme != AntiWindup::observer) return channels;
  const StateLayout& s = system.layout();
  std::size_t c = 0;  // saturation_channels' order: drone by drone (finite limits), axes x, y, z
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    if (!std::isfinite(limits[i])) continue;
    const DroneOffsets& o = s.drones[i];
    if (o.z_dim < 6 || system.controller() != Controller::robust)
      throw std::invalid_argument("sampled_saturation_channels: observer anti-windup needs the robust law's z_i");
    const Eigen::MatrixXd Ld = sampled_anti_windup_gain(design.drones.at(i), T);
    for (Eigen::Index a = 0; a < 3; ++a, ++c)
      for (Eigen::Index j = 0; j < Ld.rows(); ++j)
        if (Ld(j, a) != 0.0) channels.at(c).input.emplace_back(o.z + j, Ld(j, a));
  }
  return channels;
}

}  // namespace formpursuit
