#include "formpursuit/design/closed_loop.hpp"

namespace formpursuit {

Eigen::MatrixXd Abar_c(const DroneDesign& design, double k_nominal, double w) {
  const Eigen::MatrixXd B = drone_B(), C = drone_C();
  const int nz = design.controller_dim();
  const int n = 6 + nz;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  // Rows of x_i: the true drone driven by u = K z.
  A.topLeftCorner(6, 6) = drone_A(k_nominal + w);
  A.block(0, 6, 6, nz) = B * design.K;
  // Rows of z_i: the controller driven by ehat_i = C x_i (in the error frame).
  A.block(6, 0, nz, 6) = design.Gin * C;
  A.block(6, 6, nz, nz) = design.Gc;
  return A;
}

Eigen::MatrixXd Abar_c_derivative(const DroneDesign& design) {
  const int n = 6 + design.controller_dim();
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n, n);
  E.block(3, 3, 3, 3) = -Eigen::Matrix3d::Identity();
  return E;
}

}  // namespace formpursuit
