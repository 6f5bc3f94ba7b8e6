#pragma once
/// @file
/// Pole placement: dealing a pole list to the three axes (model.md section 5) and
/// exact single-input placement for one axis.

#include <Eigen/Dense>
#include <array>
#include <complex>
#include <vector>

#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// The axes' names in messages and JSON paths (index 0, 1, 2 of every per-axis block).
inline constexpr const char* kAxisName[3] = {"x", "y", "z"};

using PoleList = std::vector<std::complex<double>>;

/// Deals `spec` to the axes x, y, z with `per_axis` slots each: sort by real part
/// descending, |imag| ascending, input order; real poles take one slot, conjugate pairs two
/// (+imag first); round robin from a cursor starting at x, each unit to the first axis from
/// the cursor with room for the whole unit, the cursor then moving past that axis. A per-axis
/// spec is checked (per_axis poles on each axis, conjugates on the same axis) and returned as given.
/// @param path  JSON path of the pole list, prefixed to error paths (`path[k]`, `path.x`).
/// @throws ScenarioError(path, ...) if the count is not 3 per_axis ("expected N poles (3 axes
///         x P per axis), got M"), a complex pole lacks its conjugate, a pole has Re >= 0, or a
///         unit fits nowhere.
std::array<PoleList, 3> deal_poles(const PoleSpec& spec, int per_axis, const std::string& path);

/// Monic real polynomial coefficients (highest power first) with the given roots
/// (conjugate pairs multiplied as real quadratics l^2 - 2 Re(p) l + |p|^2).
/// @throws std::invalid_argument if a complex pole lacks its conjugate.
Eigen::VectorXd real_polynomial(const PoleList& poles);

/// The row k (1 x n) with eig(A + b k) = poles, for single-input (A, b): Ackermann's
/// formula (exact for repeated poles) after the preliminary feedback k0 = -b^T A / b^T b,
/// which removes A's component along b: with A0 = A + b k0 = (I - b b^T / b^T b) A,
/// k1 = -e_n^T C0^{-1} p(A0) (C0 the controllability matrix of (A0, b), computed as
/// k1 = -y^T p(A0) with C0^T y = e_n) and k = k1 + k0. Entries in b's rows of A (a plant's own
/// damping) thus never enter C0, whose condition would grow like their (n-1)-th power.
/// Meant for small n (<= ~14): cond(C0) grows quickly with n. The result is verified: every
/// pole p must satisfy sigma_min(A + b k - p I) <= 1e-8 max |pole| (p is an exact eigenvalue
/// of a matrix that close to the computed closed loop).
/// @throws DesignError if an entry of A, b or a pole is not finite; if (A, b) is not
///         controllable (the column-equilibrated C0 has reciprocal condition number below
///         1e-14); if C0 or k overflow; or if the verification fails ("the requested pole p is
///         not achieved to working precision").
/// @throws std::invalid_argument if the sizes of A, b and poles disagree.
Eigen::RowVectorXd place_single_input(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                      const Eigen::Ref<const Eigen::VectorXd>& b,
                                      const PoleList& poles);

}  // namespace formpursuit
