#include "formpursuit/design/pole_placement.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/numerics/spectral.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;


// A conjugate is matched up to rounding of the value as written (JSON decimals parse to the
// same double for p and its conjugate, so in practice the match is exact).
constexpr double kConjugateTol = 1e-12;

// The controllability matrix of an uncontrollable pair is singular in exact arithmetic and
// has sigma_min / sigma_max ~ eps after rounding; below 1e-14 the pair is not controllable
// to working precision (Ackermann's gain would be dominated by rounding).
constexpr double kControllabilityRcond = 1e-14;

// The gain is accepted when every requested pole p is an exact eigenvalue of a matrix within
// 1e-8 max_j |p_j| (2-norm) of the computed closed loop A + b k: sigma_min(A + b k - p I) is
// that distance (a backward error, meaningful for repeated poles too, whose computed
// eigenvalues would scatter like eps^(1/r)). A correct gain leaves rounding of the closed-loop
// entries, ~eps times the largest of them: 1e-8 admits entries up to ~1e7 times the poles,
// while a gain whose cancellation lost the poles (|k_i*| ~ 1e16 or more against poles of
// order 1, or an observer gain ~k_i*^2 beyond ~1e8) leaves a residual of the order of the poles.
constexpr double kPlacementResidualTol = 1e-8;

void verify_placement(const Eigen::MatrixXd& closed_loop, const PoleList& poles, double gain_max) {
  double scale = 0.0;
  for (const Complex& p : poles) scale = std::max(scale, std::abs(p));
  // The SVD resolves sigma_min only to ~eps ||A + b k||: the test below means something only if
  // that is a tenth of the tolerance, i.e. ||A + b k||_F <= 4.5e6 max |pole|. A larger closed loop
  // (an observer gain ~k_i*^2 for k_i* >~ 1e3) cannot be checked, hence not trusted.
  const double norm = closed_loop.norm();
  if (!(std::numeric_limits<double>::epsilon() * norm <= 0.1 * kPlacementResidualTol * scale)) {
    throw DesignError("place_single_input: the closed loop A + b k has norm " + format_significant(norm) +
                      ", more than " + format_significant(0.1 * kPlacementResidualTol / std::numeric_limits<double>::epsilon()) +
                      " times the largest pole (" + format_significant(scale) +
                      "): its poles cannot be verified to working precision (the gain must cancel the plant's entries, "
                      "which are too large against the poles)");
  }
  const Eigen::Index n = closed_loop.rows();
  const Eigen::MatrixXcd M = closed_loop.cast<Complex>();
  for (const Complex& p : poles) {
    const Eigen::MatrixXcd D = M - p * Eigen::MatrixXcd::Identity(n, n);
    const double residual = smallest_singular_value(D);
    if (!(residual <= kPlacementResidualTol * scale)) {
      throw DesignError("place_single_input: the requested pole " + format_complex(p) +
                        " is not achieved to working precision: sigma_min(A + b k - p I) = " +
                        format_significant(residual) + " exceeds " + format_significant(kPlacementResidualTol) +
                        " x max |pole| = " + format_significant(kPlacementResidualTol * scale) +
                        "; the gain has entries up to " + format_significant(gain_max) +
                        ", which cancel the plant's entries only to rounding (2.2e-16 relative to their size)");
    }
  }
}

bool is_conjugate(Complex a, Complex b) {
  return std::abs(a - std::conj(b)) <= kConjugateTol * std::max(1.0, std::abs(a));
}

/// Re < 0 for every pole; `prefix` names the list ("path" or "path.x").
void check_stable(const PoleList& poles, const std::string& prefix) {
  for (std::size_t k = 0; k < poles.size(); ++k) {
    if (!(poles[k].real() < 0.0)) {
      throw ScenarioError(prefix + "[" + std::to_string(k) + "]",
                          "pole " + format_complex(poles[k]) + " has Re >= 0; poles must lie in the open left half-plane");
    }
  }
}

/// A unit is one real pole or a conjugate pair (+imag first). Built from the sorted list;
/// each complex pole is paired with the first unused conjugate.
std::vector<PoleList> make_units(const PoleList& sorted, const std::string& prefix) {
  std::vector<PoleList> units;
  std::vector<bool> used(sorted.size(), false);
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    if (used[k]) continue;
    used[k] = true;
    const Complex p = sorted[k];
    if (p.imag() == 0.0) {
      units.push_back({p});
      continue;
    }
    std::size_t j = k + 1;
    while (j < sorted.size() && (used[j] || !is_conjugate(sorted[j], p))) ++j;
    if (j == sorted.size()) {
      throw ScenarioError(prefix, "complex pole " + format_complex(p) + " is listed without its conjugate " +
                                      format_complex(std::conj(p)));
    }
    used[j] = true;
    units.push_back(p.imag() > 0 ? PoleList{p, sorted[j]} : PoleList{sorted[j], p});
  }
  return units;
}

/// Sort by real part descending, then |imag| ascending, then input order (stable sort).
PoleList sorted_for_dealing(const PoleList& poles) {
  PoleList sorted = poles;
  std::stable_sort(sorted.begin(), sorted.end(), [](Complex a, Complex b) {
    if (a.real() != b.real()) return a.real() > b.real();
    return std::abs(a.imag()) < std::abs(b.imag());
  });
  return sorted;
}

std::array<PoleList, 3> deal_flat(const PoleList& poles, int per_axis, const std::string& path) {
  const std::size_t expected = 3 * static_cast<std::size_t>(per_axis);
  if (poles.size() != expected) {
    throw ScenarioError(path, "expected " + std::to_string(expected) + " poles (3 axes x " + std::to_string(per_axis) +
                                  " per axis), got " + std::to_string(poles.size()));
  }
  check_stable(poles, path);
  std::array<PoleList, 3> axes;
  int cursor = 0;
  for (const PoleList& unit : make_units(sorted_for_dealing(poles), path)) {
    int chosen = -1;
    for (int step = 0; step < 3 && chosen < 0; ++step) {
      const int axis = (cursor + step) % 3;
      if (axes[axis].size() + unit.size() <= static_cast<std::size_t>(per_axis)) chosen = axis;
    }
    if (chosen < 0) {
      throw ScenarioError(path, "cannot deal the poles to the axes: the conjugate pair " + format_complex(unit[0]) +
                                    ", " + format_complex(unit[1]) + " fits on no axis (" + std::to_string(per_axis) +
                                    " slots each); give the poles per axis as {\"x\": [...], \"y\": [...], \"z\": [...]}");
    }
    axes[chosen].insert(axes[chosen].end(), unit.begin(), unit.end());
    cursor = (chosen + 1) % 3;
  }
  return axes;
}

std::array<PoleList, 3> check_per_axis(const PoleSpec& spec, int per_axis, const std::string& path) {
  for (int a = 0; a < 3; ++a) {
    const std::string prefix = path + "." + kAxisName[a];
    if (spec.axes[a].size() != static_cast<std::size_t>(per_axis)) {
      throw ScenarioError(prefix, "expected " + std::to_string(per_axis) + " poles for axis " + kAxisName[a] +
                                      ", got " + std::to_string(spec.axes[a].size()));
    }
    check_stable(spec.axes[a], prefix);
    make_units(sorted_for_dealing(spec.axes[a]), prefix);  // conjugates present on the same axis
  }
  return spec.axes;
}

}  // namespace

std::array<PoleList, 3> deal_poles(const PoleSpec& spec, int per_axis, const std::string& path) {
  if (per_axis < 0) throw std::invalid_argument("deal_poles: per_axis must be >= 0");
  return spec.per_axis ? check_per_axis(spec, per_axis, path) : deal_flat(spec.flat, per_axis, path);
}

Eigen::VectorXd real_polynomial(const PoleList& poles) {
  // Real factors (l - r) and, per conjugate pair, l^2 - 2 Re(p) l + |p|^2: real arithmetic only.
  Eigen::VectorXd c = Eigen::VectorXd::Ones(1);
  auto multiply = [&c](const Eigen::VectorXd& factor) {
    Eigen::VectorXd out = Eigen::VectorXd::Zero(c.size() + factor.size() - 1);
    for (Eigen::Index i = 0; i < c.size(); ++i) out.segment(i, factor.size()) += c(i) * factor;
    c = out;
  };
  std::vector<bool> used(poles.size(), false);
  for (std::size_t k = 0; k < poles.size(); ++k) {
    if (used[k]) continue;
    used[k] = true;
    const Complex p = poles[k];
    if (p.imag() == 0.0) {
      multiply(Eigen::Vector2d(1.0, -p.real()));
      continue;
    }
    std::size_t j = k + 1;
    while (j < poles.size() && (used[j] || !is_conjugate(poles[j], p))) ++j;
    if (j == poles.size()) throw std::invalid_argument("real_polynomial: pole " + format_complex(p) + " lacks its conjugate");
    used[j] = true;
    multiply(Eigen::Vector3d(1.0, -2.0 * p.real(), std::norm(p)));
  }
  return c;
}

Eigen::RowVectorXd place_single_input(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                      const Eigen::Ref<const Eigen::VectorXd>& b,
                                      const PoleList& poles) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n || b.size() != n || static_cast<Eigen::Index>(poles.size()) != n) {
    throw std::invalid_argument("place_single_input: expected A n x n, b of n entries and n poles, got A " +
                                std::to_string(A.rows()) + " x " + std::to_string(A.cols()) + ", b of " +
                                std::to_string(b.size()) + ", " + std::to_string(poles.size()) + " poles");
  }
  if (n == 0) return Eigen::RowVectorXd(0);
  // Inf or NaN would reach the SVD below (Eigen's JacobiSVD does not terminate sanely on
  // them): refuse first.
  if (!A.allFinite() || !b.allFinite()) throw DesignError("place_single_input: A or b has an entry that is not finite");
  for (const Complex& p : poles) {
    if (!std::isfinite(p.real()) || !std::isfinite(p.imag()))
      throw DesignError("place_single_input: the pole " + format_complex(p) + " is not finite");
  }
  const double bb = b.squaredNorm();
  if (!(bb > 0.0) || !std::isfinite(bb)) throw DesignError("place_single_input: (A, b) is not controllable (b = 0)");
  // Preliminary feedback k0 = -b^T A / b^T b removes from A its component along b, the one
  // any feedback changes anyway: A0 = (I - b b^T / b^T b) A. (A0, b) has the same
  // controllable subspace as (A, b) (feedback invariance) and A + b (k1 + k0) = A0 + b k1, so
  // placing for (A0, b) places for (A, b). Entries of A in b's rows (the drone's damping
  // -k_i* in the row its input drives) no longer enter the controllability matrix, whose
  // condition would otherwise grow like |k_i*|^(n-1) and overflow for |k_i*| ~ 1e60.
  const Eigen::RowVectorXd k0 = -(b.transpose() * A) / bb;
  const Eigen::MatrixXd A0 = A + b * k0;
  // Controllability matrix with columns scaled to unit norm: the scaling removes the growth
  // ||A^k b|| ~ ||A||^k from the conditioning test without changing the kernel.
  Eigen::MatrixXd C(n, n);
  C.col(0) = b;
  for (Eigen::Index k = 1; k < n; ++k) C.col(k) = A0 * C.col(k - 1);
  if (!C.allFinite()) throw DesignError("place_single_input: the controllability matrix overflows the double range");
  const Eigen::VectorXd col_norms = C.colwise().norm().transpose();
  if (!(col_norms.minCoeff() > 0.0)) throw DesignError("place_single_input: (A, b) is not controllable (some A^k b vanishes)");
  const Eigen::MatrixXd Cs = C * col_norms.cwiseInverse().asDiagonal();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Cs.transpose(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  const double rcond = sv(n - 1) / sv(0);
  if (!(rcond >= kControllabilityRcond)) {
    throw DesignError("place_single_input: (A, b) is not controllable: the controllability matrix is numerically "
                      "singular (reciprocal condition number " + format_significant(rcond) + " < " +
                      format_significant(kControllabilityRcond) + ")");
  }
  // Cs = C D^{-1} with D = diag(col_norms): C^T y = e_n  <=>  Cs^T y = e_n / col_norms(n-1);
  // then k1 = -y^T p(A0) (Ackermann).
  const Eigen::VectorXd rhs = Eigen::VectorXd::Unit(n, n - 1) / col_norms(n - 1);
  const Eigen::VectorXd y = svd.solve(rhs);
  const Eigen::VectorXd p = real_polynomial(poles);
  Eigen::MatrixXd pA = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index j = 0; j < p.size(); ++j) {
    pA = pA * A0;
    pA.diagonal().array() += p(j);
  }
  const Eigen::RowVectorXd k = -(y.transpose() * pA) + k0;
  if (!k.allFinite()) throw DesignError("place_single_input: the gain overflows the double range");
  verify_placement(A + b * k, poles, k.cwiseAbs().maxCoeff());
  return k;
}

}  // namespace formpursuit
