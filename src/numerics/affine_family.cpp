#include "formpursuit/numerics/affine_family.hpp"

#include <lapacke.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/KroneckerProduct>

#include "formpursuit/core/errors.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::MatrixXcd;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = std::numeric_limits<double>::epsilon();

// Eigenvalues of one block

// Eigenvalues of a real quasi-triangular Schur factor T (1 x 1 and 2 x 2 diagonal blocks).
template <typename Visit>
void visit_schur_eigenvalues(const MatrixXd& T, Visit visit) {
  const Index n = T.rows();
  for (Index i = 0; i < n;) {
    if (i + 1 < n && T(i + 1, i) != 0.0) {
      const double a = T(i, i), b = T(i, i + 1), c = T(i + 1, i), d = T(i + 1, i + 1);
      const double mean = 0.5 * (a + d), half = 0.5 * (a - d);
      const double disc = half * half + b * c;
      if (disc < 0.0) {
        visit(Complex(mean, std::sqrt(-disc)));
        visit(Complex(mean, -std::sqrt(-disc)));
      } else {
        visit(Complex(mean + std::sqrt(disc), 0.0));
        visit(Complex(mean - std::sqrt(disc), 0.0));
      }
      i += 2;
    } else {
      visit(Complex(T(i, i), 0.0));
      i += 1;
    }
  }
}

// Eigenvalues of an upper Hessenberg matrix (column-major h, leading dimension ld, order n),
// overwritten: the double-shift QR iteration of EISPACK hqr (Numerical Recipes' form, 1-based
// below), eigenvalues only, so each step updates just the active window [l, nn] and not the
// whole Schur form (Eigen's RealSchur does: twice the work). Returns false if some eigenvalue
// takes more than 30 iterations; the caller then falls back to Eigen.
bool hqr_eigenvalues(double* h, int n, int ld, double* wr, double* wi) {
  auto a = [h, ld](int i, int j) -> double& { return h[(i - 1) + static_cast<std::ptrdiff_t>(j - 1) * ld]; };
  auto sign = [](double x, double y) { return y >= 0.0 ? std::abs(x) : -std::abs(x); };
  double anorm = 0.0;
  for (int i = 1; i <= n; ++i)
    for (int j = std::max(i - 1, 1); j <= n; ++j) anorm += std::abs(a(i, j));
  int nn = n;
  double t = 0.0;
  while (nn >= 1) {
    int its = 0, l = 0;
    do {
      for (l = nn; l >= 2; --l) {  // look for a negligible subdiagonal entry
        double s = std::abs(a(l - 1, l - 1)) + std::abs(a(l, l));
        if (s == 0.0) s = anorm;
        if (std::abs(a(l, l - 1)) <= kEps * s) {
          a(l, l - 1) = 0.0;
          break;
        }
      }
      double x = a(nn, nn);
      if (l == nn) {  // one root found
        wr[nn - 1] = x + t;
        wi[nn - 1] = 0.0;
        --nn;
      } else {
        double y = a(nn - 1, nn - 1), w = a(nn, nn - 1) * a(nn - 1, nn);
        if (l == nn - 1) {  // two roots found
          const double p = 0.5 * (y - x), q = p * p + w;
          double z = std::sqrt(std::abs(q));
          x += t;
          if (q >= 0.0) {
            z = p + sign(z, p);
            wr[nn - 2] = wr[nn - 1] = x + z;
            if (z != 0.0) wr[nn - 1] = x - w / z;
            wi[nn - 2] = wi[nn - 1] = 0.0;
          } else {
            wr[nn - 2] = wr[nn - 1] = x + p;
            wi[nn - 2] = z;
            wi[nn - 1] = -z;
          }
          nn -= 2;
        } else {
          if (its == 30) return false;
          if (its == 10 || its == 20) {  // exceptional shift
            t += x;
            for (int i = 1; i <= nn; ++i) a(i, i) -= x;
            const double s = std::abs(a(nn, nn - 1)) + std::abs(a(nn - 1, nn - 2));
            y = x = 0.75 * s;
            w = -0.4375 * s * s;
          }
          ++its;
          int m = nn - 2;
          double p = 0.0, q = 0.0, r = 0.0, z = 0.0;
          for (; m >= l; --m) {  // form the shift and look for two small subdiagonal entries
            z = a(m, m);
            r = x - z;
            double s = y - z;
            p = (r * s - w) / a(m + 1, m) + a(m, m + 1);
            q = a(m + 1, m + 1) - z - r - s;
            r = a(m + 2, m + 1);
            s = std::abs(p) + std::abs(q) + std::abs(r);
            p /= s, q /= s, r /= s;
            if (m == l) break;
            const double u = std::abs(a(m, m - 1)) * (std::abs(q) + std::abs(r));
            const double v = std::abs(p) * (std::abs(a(m - 1, m - 1)) + std::abs(z) + std::abs(a(m + 1, m + 1)));
            if (u <= kEps * v) break;
          }
          for (int i = m + 2; i <= nn; ++i) {
            a(i, i - 2) = 0.0;
            if (i != m + 2) a(i, i - 3) = 0.0;
          }
          for (int k = m; k <= nn - 1; ++k) {  // the double-shift QR step on rows l..nn
            if (k != m) {
              p = a(k, k - 1);
              q = a(k + 1, k - 1);
              r = k != nn - 1 ? a(k + 2, k - 1) : 0.0;
              if ((x = std::abs(p) + std::abs(q) + std::abs(r)) != 0.0) p /= x, q /= x, r /= x;
            }
            const double s = sign(std::sqrt(p * p + q * q + r * r), p);
            if (s == 0.0) continue;
            if (k == m) {
              if (l != m) a(k, k - 1) = -a(k, k - 1);
            } else {
              a(k, k - 1) = -s * x;
            }
            p += s;
            x = p / s, y = q / s, z = r / s;
            q /= p, r /= p;
            for (int j = k; j <= nn; ++j) {
              p = a(k, j) + q * a(k + 1, j);
              if (k != nn - 1) {
                p += r * a(k + 2, j);
                a(k + 2, j) -= p * z;
              }
              a(k + 1, j) -= p * y;
              a(k, j) -= p * x;
            }
            const int mmin = std::min(nn, k + 3);
            for (int i = l; i <= mmin; ++i) {
              p = x * a(i, k) + y * a(i, k + 1);
              if (k != nn - 1) {
                p += z * a(i, k + 2);
                a(i, k + 2) -= p * r;
              }
              a(i, k + 1) -= p * q;
              a(i, k) -= p;
            }
          }
        }
      }
    } while (nn >= 1 && l < nn - 1);
  }
  return true;
}

// Real Schur factor of an upper Hessenberg H (no Hessenberg reduction needed).
MatrixXd hessenberg_schur(const MatrixXd& H) {
  Eigen::RealSchur<MatrixXd> schur(H.rows());
  // matrixQ is only read when computeU is true; H is a placeholder of the right type.
  schur.computeFromHessenberg(H, H, false);
  if (schur.info() != Eigen::Success) throw NumericalError("Hessenberg QR iteration did not converge");
  return schur.matrixT();
}

std::vector<Complex> general_eigenvalues(const MatrixXd& M) {
  Eigen::EigenSolver<MatrixXd> solver(M, false);
  if (solver.info() != Eigen::Success) throw NumericalError("eigenvalue computation did not converge");
  const auto& e = solver.eigenvalues();
  return {e.data(), e.data() + e.size()};
}

// ---------------------------------------------------------------------------------------
// Crossings

// X (+) conj(X) = X kron I + I kron conj(X): eigenvalues l_i + conj(l_j). For a real X this is
// the Kronecker sum X (+) X.
template <class Matrix>
Matrix kronecker_sum(const Matrix& X) {
  const Matrix I = Matrix::Identity(X.rows(), X.cols());
  return Eigen::kroneckerProduct(X, I).eval() + Eigen::kroneckerProduct(I, X.conjugate()).eval();
}

// The acceptance rule of kCrossingImaginaryTolerance for s = alpha / beta, already divided in
// the pencil's own arithmetic (real division for dggev, complex for zggev).
bool is_real_finite_crossing(double beta_abs, double re, double im) {
  if (beta_abs < 1e-300) return false;  // infinite eigenvalue: no finite crossing
  if (!std::isfinite(re) || !std::isfinite(im)) return false;
  return std::abs(im) <= kCrossingImaginaryTolerance * (1.0 + std::abs(re));
}

[[noreturn]] void qz_failed(const char* routine, lapack_int info, lapack_int n) {
  throw NumericalError(std::string(routine) + " failed (info " + std::to_string(info) +
                       (info < 0 ? ": illegal argument" : info <= n ? ": QZ iteration failed" : ": other failure") +
                       ") while searching the imaginary-axis crossings");
}

// Real finite crossings of the real pencil A x = s B x (dggev).
void pencil_crossings(MatrixXd A, MatrixXd B, std::vector<double>& out) {
  const auto n = static_cast<lapack_int>(A.rows());
  if (n == 0) return;
  Eigen::VectorXd alphar(n), alphai(n), beta(n);
  double unused = 0.0;  // no eigenvectors are requested (jobvl = jobvr = 'N')
  const lapack_int info = LAPACKE_dggev(LAPACK_COL_MAJOR, 'N', 'N', n, A.data(), n, B.data(), n, alphar.data(),
                                        alphai.data(), beta.data(), &unused, 1, &unused, 1);
  if (info != 0) qz_failed("LAPACKE_dggev", info, n);
  for (lapack_int k = 0; k < n; ++k) {
    const double re = alphar(k) / beta(k), im = alphai(k) / beta(k);
    if (is_real_finite_crossing(std::abs(beta(k)), re, im)) out.push_back(re);
  }
}

// Real finite crossings of the complex pencil A x = s B x (zggev).
void pencil_crossings(MatrixXcd A, MatrixXcd B, std::vector<double>& out) {
  const auto n = static_cast<lapack_int>(A.rows());
  if (n == 0) return;
  Eigen::VectorXcd alpha(n), beta(n);
  auto* a = reinterpret_cast<lapack_complex_double*>(A.data());
  auto* b = reinterpret_cast<lapack_complex_double*>(B.data());
  const lapack_int info = LAPACKE_zggev(LAPACK_COL_MAJOR, 'N', 'N', n, a, n, b, n,
                                        reinterpret_cast<lapack_complex_double*>(alpha.data()),
                                        reinterpret_cast<lapack_complex_double*>(beta.data()), nullptr, n, nullptr, n);
  if (info != 0) qz_failed("LAPACKE_zggev", info, n);
  for (lapack_int k = 0; k < n; ++k) {
    const Complex s = alpha(k) / beta(k);
    if (is_real_finite_crossing(std::abs(beta(k)), s.real(), s.imag())) out.push_back(s.real());
  }
}

// The one crossing routine: both pencils of the file comment, for either scalar type.
template <class Matrix>
std::vector<double> crossings(const Matrix& M0, const Matrix& M1) {
  if (M0.rows() != M0.cols() || M1.rows() != M0.rows() || M1.cols() != M0.cols())
    throw std::invalid_argument("imaginary_axis_crossings: M0 and M1 must be square and of equal size");
  std::vector<double> cuts;
  pencil_crossings(M0, -M1, cuts);
  pencil_crossings(kronecker_sum(M0), -kronecker_sum(M1), cuts);
  std::sort(cuts.begin(), cuts.end());
  return cuts;
}

}  // namespace

std::vector<double> imaginary_axis_crossings(const AffineFamily& family) { return crossings(family.A0, family.E); }

std::vector<double> imaginary_axis_crossings(const ComplexAffineFamily& family) {
  return crossings(family.M0, family.M1);
}

// ---------------------------------------------------------------------------------------
// Abscissa evaluator

AbscissaEvaluator::AbscissaEvaluator(std::vector<AffineFamily> blocks) : blocks_(std::move(blocks)) {
  for (const auto& b : blocks_) {
    if (b.A0.rows() != b.A0.cols() || b.E.rows() != b.A0.rows() || b.E.cols() != b.A0.cols())
      throw std::invalid_argument("AbscissaEvaluator: blocks must be square with A0 and E of equal size");
    Prepared p;
    const Index n = b.A0.rows();
    Eigen::JacobiSVD<MatrixXd> svd(b.E, Eigen::ComputeFullU);
    const auto& s = svd.singularValues();
    // Rank <= 1 up to rounding (Abar_ci blocks: exactly -e_v e_v^T).
    if (n >= 1 && (s.size() < 2 || s(1) <= 1e-13 * s(0))) {
      // Q1^T u = +-|u| e1, then a Hessenberg reduction that keeps e1: Q = Q1 Qh.
      Eigen::HouseholderQR<MatrixXd> qr(svd.matrixU().col(0));
      const MatrixXd Q1 = qr.householderQ();
      Eigen::HessenbergDecomposition<MatrixXd> hess(Q1.transpose() * b.A0 * Q1);
      const MatrixXd Q = Q1 * MatrixXd(hess.matrixQ());
      const MatrixXd Et = Q.transpose() * b.E * Q;
      // Q e1 spans range(E), so Q^T E Q is zero below its first row; check it, and keep the
      // general path if rounding says otherwise.
      if (n == 1 || Et.bottomRows(n - 1).norm() <= 1e-12 * std::max(1.0, b.E.norm())) {
        p.rank_one = true;
        p.H0 = MatrixXd(hess.matrixH());
        p.r = Et.row(0);
      }
    }
    prepared_.push_back(std::move(p));
  }
}

Index AbscissaEvaluator::size() const {
  Index n = 0;
  for (const auto& b : blocks_) n += b.A0.rows();
  return n;
}

namespace {

// Eigenvalues of H0 + w e1 r^T (upper Hessenberg): the lean QR iteration on a stack copy
// for the usual small blocks, Eigen's RealSchur if that does not converge.
template <typename Visit>
void rank_one_eigenvalues(const MatrixXd& H0, const Eigen::RowVectorXd& r, double w, Visit visit) {
  constexpr int kStack = 32;
  const auto n = static_cast<int>(H0.rows());
  std::array<double, kStack * kStack> stack_h;
  std::array<double, kStack> stack_wr, stack_wi;
  std::vector<double> heap_h, heap_wr, heap_wi;
  double *h = stack_h.data(), *wr = stack_wr.data(), *wi = stack_wi.data();
  if (n > kStack) {
    heap_h.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
    heap_wr.resize(static_cast<std::size_t>(n));
    heap_wi.resize(static_cast<std::size_t>(n));
    h = heap_h.data(), wr = heap_wr.data(), wi = heap_wi.data();
  }
  Eigen::Map<MatrixXd> H(h, n, n);
  H = H0;
  H.row(0) += w * r;
  bool finite = hqr_eigenvalues(h, n, n, wr, wi);
  for (int k = 0; finite && k < n; ++k) finite = std::isfinite(wr[k]) && std::isfinite(wi[k]);
  if (finite) {
    for (int k = 0; k < n; ++k) visit(Complex(wr[k], wi[k]));
    return;
  }
  MatrixXd again = H0;
  again.row(0) += w * r;
  visit_schur_eigenvalues(hessenberg_schur(again), visit);
}

}  // namespace

double AbscissaEvaluator::abscissa(double w) const {
  double a = -kInf;
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    const Prepared& p = prepared_[k];
    if (p.rank_one) {
      rank_one_eigenvalues(p.H0, p.r, w, [&](Complex l) { a = std::max(a, l.real()); });
    } else {
      for (const Complex& l : general_eigenvalues(blocks_[k].at(w))) a = std::max(a, l.real());
    }
  }
  return a;
}

std::vector<Complex> AbscissaEvaluator::eigenvalues(double w) const {
  std::vector<Complex> out;
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    const Prepared& p = prepared_[k];
    if (p.rank_one) {
      rank_one_eigenvalues(p.H0, p.r, w, [&](Complex l) { out.push_back(l); });
    } else {
      const auto e = general_eigenvalues(blocks_[k].at(w));
      out.insert(out.end(), e.begin(), e.end());
    }
  }
  return out;
}

}  // namespace formpursuit
