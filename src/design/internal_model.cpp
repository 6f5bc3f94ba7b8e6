#include "formpursuit/design/internal_model.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/exosystem.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;

// Splitting a cluster tightens its tolerance by this factor; splitting stops (and the
// decision is reported as ambiguous) once the tolerance would fall below rank_tol.
constexpr double kSplitFactor = 1e-2;

// A defective eigenvalue of index k is scattered by rounding (backward error ~ eps ||M||,
// amplified by the eigenvector conditioning) over a radius of about (kRoundoff)^{1/k} ||M||.
// A cluster whose ranks say "one eigenvalue of index k" is accepted only if its spread fits
// that radius (or rank_tol, the resolution of the rank test itself); a wider cluster holds
// distinct eigenvalues that merely look defective at the rank threshold, and is split.
constexpr double kRoundoff = 1e-13;

// q(Ups_i) is exactly zero in exact arithmetic; Horner's rounding error relative to
// max(1, ||Ups_i||_F)^m is ~m 2^m eps < 1e-11 for m <= 12, while a wrong index leaves
// q(Ups_i) of the order of the eigenvalue gaps. 1e-8 separates the two.
constexpr double kVerificationTol = 1e-8;

// polynomial_from_roots: the imaginary parts of the product of conjugate-paired factors are
// rounding errors (~m eps relative); anything above this means the roots were not
// closed under conjugation.
constexpr double kRealCoefficientTol = 1e-10;

double spectral_norm(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  if (M.size() == 0) return 0.0;
  return Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues()(0);
}

/// Orders eigenvalues by real part descending, then |imag| ascending, then +imag first,
/// so that conjugate pairs are adjacent with the upper one first.
bool root_order(const Complex& a, const Complex& b) {
  if (a.real() != b.real()) return a.real() > b.real();
  if (std::abs(a.imag()) != std::abs(b.imag())) return std::abs(a.imag()) < std::abs(b.imag());
  return a.imag() > b.imag();
}

/// Algebraic multiplicity and index of l from the nullities of (M - l I)^k, computed by the
/// staircase (Kublanovskaya / Golub-Wilkinson) deflation: with V = [V1, V0] the right singular
/// vectors of D (V0 spanning its numerical kernel), V^* D V = [[D2, 0*], [*, 0]] up to the
/// threshold, and nullity (D^k) = nullity (D) + nullity (D2^{k-1}). Each step thresholds the
/// singular values of a matrix of size ~||D|| rather than of the power D^k, whose small singular
/// values would shrink like gap^k and be mistaken for zeros.
struct JordanCount {
  int multiplicity{0};
  int index{0};
};

JordanCount jordan_count(const Eigen::MatrixXcd& D, double threshold) {
  JordanCount count;
  Eigen::MatrixXcd Dk = D;
  while (Dk.rows() > 0) {
    const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(Dk, Eigen::ComputeFullV);
    const Eigen::Index rank = (svd.singularValues().array() > threshold).count();
    const Eigen::Index nullity = Dk.rows() - rank;
    if (nullity == 0) break;
    count.multiplicity += static_cast<int>(nullity);
    ++count.index;
    const Eigen::MatrixXcd V1 = svd.matrixV().leftCols(rank);
    Dk = V1.adjoint() * Dk * V1;
  }
  return count;
}

/// Decides the Jordan structure of M eigenvalue cluster by eigenvalue cluster.
class JordanAnalysis {
 public:
  JordanAnalysis(const Eigen::Ref<const Eigen::MatrixXd>& M, double cluster_tol, double rank_tol)
      : M_(M), scale_(std::max(1.0, spectral_norm(M))), rank_tol_(rank_tol) {
    const Eigen::EigenSolver<Eigen::MatrixXd> solver(M_, false);
    if (solver.info() != Eigen::Success) throw DesignError("eigenvalue_indices: the eigenvalue iteration failed");
    const Eigen::VectorXcd values = solver.eigenvalues();
    eig_.assign(values.data(), values.data() + values.size());
    assigned_.assign(eig_.size(), false);
    std::vector<int> order(eig_.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return root_order(eig_[a], eig_[b]); });
    for (int seed : order) {
      if (!assigned_[seed]) decide(linkage(seed, cluster_tol, all_unassigned()), cluster_tol);
    }
    if (std::find(assigned_.begin(), assigned_.end(), false) != assigned_.end()) {
      throw std::logic_error("eigenvalue_indices: an eigenvalue was left unassigned");
    }
    std::stable_sort(result_.begin(), result_.end(),
                     [](const EigenvalueIndex& a, const EigenvalueIndex& b) { return root_order(a.value, b.value); });
  }

  std::vector<EigenvalueIndex> result() const { return result_; }

 private:
  std::vector<int> all_unassigned() const {
    std::vector<int> out;
    for (std::size_t k = 0; k < eig_.size(); ++k) {
      if (!assigned_[k]) out.push_back(static_cast<int>(k));
    }
    return out;
  }

  /// The single-linkage cluster of `seed` within `pool` at distance tol * scale.
  std::vector<int> linkage(int seed, double tol, const std::vector<int>& pool) const {
    std::vector<int> cluster{seed};
    for (std::size_t head = 0; head < cluster.size(); ++head) {
      for (int k : pool) {
        const bool member = std::find(cluster.begin(), cluster.end(), k) != cluster.end();
        if (!member && std::abs(eig_[k] - eig_[cluster[head]]) <= tol * scale_) cluster.push_back(k);
      }
    }
    return cluster;
  }

  Complex mean(const std::vector<int>& members) const {
    Complex sum{0.0, 0.0};
    for (int k : members) sum += eig_[k];
    return sum / static_cast<double>(members.size());
  }

  /// The unassigned eigenvalues (outside `members`) matching the conjugates of `members`.
  std::vector<int> conjugates(const std::vector<int>& members) const {
    std::vector<int> out;
    for (int j : members) {
      int best = -1;
      for (std::size_t k = 0; k < eig_.size(); ++k) {
        const bool taken = assigned_[k] || std::find(members.begin(), members.end(), k) != members.end() ||
                           std::find(out.begin(), out.end(), k) != out.end();
        if (!taken && (best < 0 || std::abs(eig_[k] - std::conj(eig_[j])) < std::abs(eig_[best] - std::conj(eig_[j])))) {
          best = static_cast<int>(k);
        }
      }
      if (best < 0) throw std::logic_error("eigenvalue_indices: a complex eigenvalue of a real matrix lacks its conjugate");
      out.push_back(best);
    }
    return out;
  }

  /// The `count` unassigned eigenvalues nearest to l outside `exclude`, on l's side of the real axis.
  std::vector<int> nearest(Complex l, std::size_t count, const std::vector<int>& exclude) const {
    std::vector<int> pool;
    for (int k : all_unassigned()) {
      const bool excluded = std::find(exclude.begin(), exclude.end(), k) != exclude.end();
      const bool other_side = l.imag() * eig_[k].imag() < 0.0 && std::abs(l.imag()) > 0.0;
      if (!excluded && !(other_side && std::abs(eig_[k].imag()) > rank_tol_ * scale_)) pool.push_back(k);
    }
    std::stable_sort(pool.begin(), pool.end(), [&](int a, int b) { return std::abs(eig_[a] - l) < std::abs(eig_[b] - l); });
    if (pool.size() < count) throw DesignError(ambiguity(l, "it needs more eigenvalues than remain"));
    pool.resize(count);
    return pool;
  }

  std::string ambiguity(Complex l, const std::string& why) const {
    std::ostringstream msg;
    msg << "eigenvalue_indices: the Jordan structure near the eigenvalue " << l.real() << (l.imag() < 0 ? " - " : " + ")
        << std::abs(l.imag()) << "i is numerically ambiguous (" << why
        << "); make nearly equal eigenvalues exactly equal or separate them further";
    return msg.str();
  }

  /// Accepts `members` as one eigenvalue if the rank test gives it exactly their number as
  /// algebraic multiplicity; splits it (multiplicity too small: distinct eigenvalues) or grows
  /// it (too large: the computed eigenvalues of a defective eigenvalue scattered beyond tol).
  void decide(std::vector<int> members, double tol) {
    std::erase_if(members, [&](int k) { return assigned_[k]; });
    if (members.empty()) return;
    Complex l = mean(members);
    const bool real = std::abs(l.imag()) <= tol * scale_;
    if (real) l = Complex(l.real(), 0.0);
    const Eigen::MatrixXcd D = M_.cast<Complex>() - l * Eigen::MatrixXcd::Identity(M_.rows(), M_.cols());
    const JordanCount count = jordan_count(D, rank_tol_ * scale_);
    const std::size_t size = members.size();
    const std::size_t multiplicity = static_cast<std::size_t>(count.multiplicity);
    if (multiplicity == size && spread(members, l) <= scatter_radius(count.index)) {
      accept(members, l, count, real);
    } else if (multiplicity <= size) {
      split(members, tol, l);
    } else {
      std::vector<int> exclude = members;
      if (!real) {
        const std::vector<int> conj = conjugates(members);
        exclude.insert(exclude.end(), conj.begin(), conj.end());
      }
      const std::vector<int> extra = nearest(l, count.multiplicity - size, exclude);
      members.insert(members.end(), extra.begin(), extra.end());
      decide(members, tol);
    }
  }

  double spread(const std::vector<int>& members, Complex l) const {
    double out = 0.0;
    for (int k : members) out = std::max(out, std::abs(eig_[k] - l));
    return out;
  }

  double scatter_radius(int index) const {
    return std::max(rank_tol_, std::pow(kRoundoff, 1.0 / index)) * scale_;
  }

  void split(const std::vector<int>& members, double tol, Complex l) {
    const double tighter = tol * kSplitFactor;
    if (tighter < rank_tol_) throw DesignError(ambiguity(l, "the ranks give fewer eigenvalues than were computed"));
    std::vector<int> pool = members;
    while (!pool.empty()) {
      const std::vector<int> sub = linkage(pool.front(), tighter, pool);
      std::erase_if(pool, [&](int k) { return std::find(sub.begin(), sub.end(), k) != sub.end(); });
      decide(sub, tighter);
    }
  }

  void accept(const std::vector<int>& members, Complex l, JordanCount count, bool real) {
    const std::vector<int> conj = real ? std::vector<int>{} : conjugates(members);
    for (int k : members) assigned_[k] = true;
    for (int k : conj) assigned_[k] = true;
    result_.push_back({l, count.index, count.multiplicity});
    // rank (M - conj(l) I)^k = rank conj((M - l I)^k) for real M: the conjugate has the same structure.
    if (!real) result_.push_back({std::conj(l), count.index, count.multiplicity});
  }

  Eigen::MatrixXd M_;
  double scale_;
  double rank_tol_;
  std::vector<Complex> eig_;
  std::vector<bool> assigned_;
  std::vector<EigenvalueIndex> result_;
};

Eigen::MatrixXd companion(const Eigen::VectorXd& monic) {
  const Eigen::Index m = monic.size() - 1;
  Eigen::MatrixXd g1 = Eigen::MatrixXd::Zero(m, m);
  if (m > 1) g1.diagonal(1).setOnes();
  // Last row [-alpha_m, ..., -alpha_1], with alpha_k = monic(k).
  for (Eigen::Index j = 0; j < m; ++j) g1(m - 1, j) = -monic(m - j);
  return g1;
}

void check_phi(const Eigen::Ref<const Eigen::MatrixXd>& Phi, int target_order) {
  if (Phi.rows() != Phi.cols()) {
    throw std::invalid_argument("internal_model: Phi must be square, got " + std::to_string(Phi.rows()) + " x " +
                                std::to_string(Phi.cols()));
  }
  if (target_order < 0) {
    throw std::invalid_argument("internal_model: target order must be >= 0, got " + std::to_string(target_order));
  }
}

/// lcm with l^{n+1}: the zero eigenvalue gets index max(index in Phi, n+1).
void merge_target_factor(std::vector<EigenvalueIndex>& roots, int target_order, double zero_tol) {
  for (EigenvalueIndex& r : roots) {
    if (std::abs(r.value) <= zero_tol) {
      r.value = Complex(0.0, 0.0);
      r.index = std::max(r.index, target_order + 1);
      return;
    }
  }
  roots.push_back({Complex(0.0, 0.0), target_order + 1, target_order + 1});
}

}  // namespace

std::vector<EigenvalueIndex> eigenvalue_indices(const Eigen::Ref<const Eigen::MatrixXd>& M, double cluster_tol,
                                                double rank_tol) {
  if (M.rows() != M.cols()) {
    throw std::invalid_argument("eigenvalue_indices: M must be square, got " + std::to_string(M.rows()) + " x " +
                                std::to_string(M.cols()));
  }
  if (!(cluster_tol > 0.0 && rank_tol > 0.0)) throw std::invalid_argument("eigenvalue_indices: tolerances must be > 0");
  if (M.rows() == 0) return {};
  return JordanAnalysis(M, cluster_tol, rank_tol).result();
}

Eigen::VectorXd polynomial_from_roots(const std::vector<EigenvalueIndex>& roots) {
  // Multiplying conjugate factors one after the other keeps the imaginary parts at rounding level.
  std::vector<EigenvalueIndex> sorted = roots;
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const EigenvalueIndex& a, const EigenvalueIndex& b) { return root_order(a.value, b.value); });
  std::vector<Complex> c{Complex(1.0, 0.0)};
  for (const EigenvalueIndex& r : sorted) {
    for (int k = 0; k < r.index; ++k) {
      c.push_back(Complex(0.0, 0.0));
      for (std::size_t j = c.size() - 1; j > 0; --j) c[j] -= r.value * c[j - 1];
    }
  }
  double max_abs = 1.0;
  double max_imag = 0.0;
  for (const Complex& z : c) {
    max_abs = std::max(max_abs, std::abs(z));
    max_imag = std::max(max_imag, std::abs(z.imag()));
  }
  if (max_imag > kRealCoefficientTol * max_abs) {
    throw std::invalid_argument("polynomial_from_roots: the roots are not closed under conjugation");
  }
  Eigen::VectorXd out(c.size());
  for (std::size_t j = 0; j < c.size(); ++j) out(static_cast<Eigen::Index>(j)) = c[j].real();
  return out;
}

Eigen::MatrixXd evaluate_polynomial(const Eigen::VectorXd& monic, const Eigen::Ref<const Eigen::MatrixXd>& M) {
  if (M.rows() != M.cols()) throw std::invalid_argument("evaluate_polynomial: M must be square");
  const Eigen::Index n = M.rows();
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index j = 0; j < monic.size(); ++j) {
    R = R * M;
    R.diagonal().array() += monic(j);
  }
  return R;
}

InternalModel internal_model(const Eigen::Ref<const Eigen::MatrixXd>& Phi, int target_order) {
  check_phi(Phi, target_order);
  const double rank_tol = 1e-8;  // eigenvalue_indices' default
  const double scale = std::max(1.0, spectral_norm(Phi));
  std::vector<EigenvalueIndex> roots = eigenvalue_indices(Phi);
  // A decided eigenvalue within rank_tol * scale of a value cannot be told apart from it by the
  // rank test, so that is the resolution of both the sign test and the zero test.
  for (const EigenvalueIndex& r : roots) {
    if (r.value.real() < -rank_tol * scale) {
      std::ostringstream msg;
      msg << "internal_model: Phi has the eigenvalue " << r.value.real() << (r.value.imag() < 0 ? " - " : " + ")
          << std::abs(r.value.imag()) << "i with negative real part; Phi_i must have eigenvalues with Re >= 0 "
          << "(model.md section 4)";
      throw DesignError(msg.str());
    }
  }
  merge_target_factor(roots, target_order, rank_tol * scale);

  InternalModel im;
  im.min_poly = polynomial_from_roots(roots);
  im.m = static_cast<int>(im.min_poly.size()) - 1;
  im.g1 = companion(im.min_poly);
  im.g2 = Eigen::VectorXd::Unit(im.m, im.m - 1);
  im.G1 = Eigen::MatrixXd::Zero(3 * im.m, 3 * im.m);
  im.G2 = Eigen::MatrixXd::Zero(3 * im.m, 3);
  for (int a = 0; a < 3; ++a) {  // axis by axis: x's m states, then y's, then z's
    im.G1.block(a * im.m, a * im.m, im.m, im.m) = im.g1;
    im.G2.block(a * im.m, a, im.m, 1) = im.g2;
  }

  Formation formation;
  formation.Phi = Phi;
  formation.phi = Eigen::MatrixXd::Zero(3, Phi.rows());
  const Eigen::MatrixXd Ups_i = virtual_leader(formation, target_order).Ups_i;
  im.verification = evaluate_polynomial(im.min_poly, Ups_i).norm() / std::pow(std::max(1.0, Ups_i.norm()), im.m);
  if (!(im.verification <= kVerificationTol)) {
    std::ostringstream msg;
    msg << "internal_model: ||q(Ups_i)||_F / max(1, ||Ups_i||_F)^m = " << im.verification << " exceeds "
        << kVerificationTol << ": the minimal polynomial decision failed";
    throw DesignError(msg.str());
  }
  return im;
}

}  // namespace formpursuit
