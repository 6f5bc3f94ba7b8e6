#pragma once
/// @file
/// Pole placement: dealing a pole list to the three axes (model.md section 5) and
/// exact single-input placement for one axis.

#include <Eigen/Dense>
#include <array>
#include <complex>
#include <vector>

#include "formpursuit/scenario.hpp"

namespace formpursuit {

using PoleList = std::vector<std::complex<double>>;

/// Deals `spec` to the axes x, y, z with `per_axis` slots each: sort by real part
/// descending, |imag| ascending, input order; real poles take one slot, conjugate pairs two;
/// round robin from a cursor, each unit to the first axis with room.
/// @throws ScenarioError(path, ...) if the count is not 3 per_axis, a complex pole lacks
///         its conjugate, a pole has Re >= 0, or a unit fits nowhere.
std::array<PoleList, 3> deal_poles(const PoleSpec& spec, int per_axis, const std::string& path);

/// Monic real polynomial coefficients (highest power first) with the given roots
/// (conjugate pairs multiplied exactly so the coefficients are real).
Eigen::VectorXd real_polynomial(const PoleList& poles);

/// The row k (1 x n) with eig(A + b k) = poles, for single-input (A, b): Ackermann's
/// formula k = -e_n^T C^{-1} p(A) with C the controllability matrix (exact for repeated poles).
/// @throws DesignError if (A, b) is not controllable (C numerically singular).
Eigen::RowVectorXd place_single_input(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                      const Eigen::Ref<const Eigen::VectorXd>& b,
                                      const PoleList& poles);

}  // namespace formpursuit
