#include "formpursuit/design/lag.hpp"

#include <cmath>
#include <stdexcept>

#include "formpursuit/design/closed_loop.hpp"

namespace formpursuit {

namespace {
void check_tau(double tau) {
  if (!(tau >= 0.0) || !std::isfinite(tau)) throw std::invalid_argument("Abar_c_lag: tau must be finite and >= 0");
}
}  // namespace

Eigen::MatrixXd Abar_c_lag(const DroneDesign& design, double k_nominal, double w, double tau) {
  check_tau(tau);
  Eigen::MatrixXd A0 = Abar_c(design, k_nominal, w);
  if (tau == 0.0) return A0;
  const int nz = design.controller_dim();
  const int n = 6 + nz;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + 3, n + 3);
  A.topLeftCorner(n, n) = A0;
  A.block(0, 6, 6, nz).setZero();              // the drone no longer receives u = K z directly ...
  A.block(0, n, 6, 3) = drone_B();             // ... but the lagged a
  A.block(n, 6, 3, nz) = design.K / tau;       // tau a' = K z - a
  A.block(n, n, 3, 3) = -Eigen::Matrix3d::Identity() / tau;
  return A;
}

Eigen::MatrixXd Abar_c_lag_derivative(const DroneDesign& design, double tau) {
  check_tau(tau);
  const int n = 6 + design.controller_dim() + lag_states(tau);
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n, n);
  E.block(3, 3, 3, 3) = -Eigen::Matrix3d::Identity();
  return E;
}

Eigen::MatrixXd lag_inverse_tau_term(const DroneDesign& design) {
  const int nz = design.controller_dim();
  const int n = 6 + nz;
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(n + 3, n + 3);
  D.block(n, 6, 3, nz) = design.K;
  D.block(n, n, 3, 3) = -Eigen::Matrix3d::Identity();
  return D;
}

}  // namespace formpursuit
