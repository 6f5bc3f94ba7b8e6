#pragma once
/// @file
/// Closed loop (local part): Abar_ci(w) of model.md section 6 and the affine split
/// Abar_ci(w) = A0 + w E used by the robustness analysis.

#include <Eigen/Dense>

#include "formpursuit/design/design.hpp"

namespace formpursuit {

/// Abar_ci for true damping k_nominal + w: [[A_i, B K1, B K2], [L C, A_io + B K1 - L C, B K2],
/// [G2 C, 0, G1]], (12 + 3m) square.
Eigen::MatrixXd Abar_c(const DroneDesign& design, double k_nominal, double w);

/// d Abar_c / d w: the only nonzero block is -I3 in the x_i velocity rows/columns.
Eigen::MatrixXd Abar_c_derivative(const DroneDesign& design);

}  // namespace formpursuit
