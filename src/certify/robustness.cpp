#include "formpursuit/certify/robustness.hpp"

#include <lapacke.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/KroneckerProduct>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/design/closed_loop.hpp"
#include "formpursuit/core/errors.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXd;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = std::numeric_limits<double>::epsilon();

// ---------------------------------------------------------------------------------------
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

MatrixXd kronecker_sum(const MatrixXd& X) {
  const MatrixXd I = MatrixXd::Identity(X.rows(), X.cols());
  return Eigen::kroneckerProduct(X, I).eval() + Eigen::kroneckerProduct(I, X).eval();
}

// Real finite eigenvalues w of A x = w B x.
std::vector<double> real_generalised_eigenvalues(MatrixXd A, MatrixXd B) {
  const auto n = static_cast<lapack_int>(A.rows());
  if (n == 0) return {};
  Eigen::VectorXd alphar(n), alphai(n), beta(n);
  double unused = 0.0;  // no eigenvectors are requested (jobvl = jobvr = 'N')
  const lapack_int info = LAPACKE_dggev(LAPACK_COL_MAJOR, 'N', 'N', n, A.data(), n, B.data(), n, alphar.data(),
                                        alphai.data(), beta.data(), &unused, 1, &unused, 1);
  if (info != 0)
    throw NumericalError("LAPACKE_dggev failed (info " + std::to_string(info) +
                         (info < 0 ? ": illegal argument" : info <= n ? ": QZ iteration failed" : ": other failure") +
                         ") while searching the imaginary-axis crossings");
  std::vector<double> out;
  for (lapack_int k = 0; k < n; ++k) {
    if (beta(k) == 0.0) continue;  // infinite eigenvalue: no finite crossing
    const double w = alphar(k) / beta(k), wi = alphai(k) / beta(k);
    if (!std::isfinite(w)) continue;
    // A double crossing (the abscissa touching 0) splits under rounding into a complex pair
    // of size ~sqrt(eps); accept such near-real values rather than risk missing a cut.
    if (std::abs(wi) <= 1e-6 * (1.0 + std::abs(w))) out.push_back(w);
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// Robustness set helpers

// Sorted cuts inside (lo, hi), a cluster of values closer than 1e-11 (1 + |w|) kept once
// (the same crossing found by both pencils), and none that close to an edge (the sliver
// between would have a test point in the rounding noise).
std::vector<double> clustered_cuts(std::vector<double> all, double lo, double hi) {
  auto close = [](double a, double b) { return std::abs(a - b) <= 1e-11 * (1.0 + std::abs(a)); };
  std::sort(all.begin(), all.end());
  std::vector<double> cuts;
  for (double c : all) {
    if (!(c > lo && c < hi) || close(c, lo) || close(c, hi)) continue;
    if (!cuts.empty() && close(cuts.back(), c)) continue;
    cuts.push_back(c);
  }
  return cuts;
}

// Bisection on the sign of the abscissa between a Hurwitz point and a non-Hurwitz one;
// returns the Hurwitz end of the final bracket (|bracket| <= tolerance / 2).
double polish_endpoint(const AbscissaEvaluator& ev, double inside, double outside, double tolerance) {
  while (std::abs(inside - outside) > 0.5 * tolerance) {
    const double mid = 0.5 * (inside + outside);
    if (mid == inside || mid == outside) break;  // adjacent doubles: as close as it gets
    (ev.abscissa(mid) < 0.0 ? inside : outside) = mid;
  }
  return inside;
}

struct Minimum {
  double w{0.0};
  double value{kInf};
};

// Golden-section search for the minimum of the abscissa on [a, b] (a small bracket around
// the best dense sample, where the function is assumed unimodal).
Minimum golden_minimum(const AbscissaEvaluator& ev, double a, double b) {
  const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - ratio * (b - a), x2 = a + ratio * (b - a);
  double f1 = ev.abscissa(x1), f2 = ev.abscissa(x2);
  for (int it = 0; it < 60 && (b - a) > 1e-13 * (1.0 + std::abs(a)); ++it) {
    if (f1 < f2) {
      b = x2, x2 = x1, f2 = f1;
      x1 = b - ratio * (b - a), f1 = ev.abscissa(x1);
    } else {
      a = x1, x1 = x2, f1 = f2;
      x2 = a + ratio * (b - a), f2 = ev.abscissa(x2);
    }
  }
  return f1 < f2 ? Minimum{x1, f1} : Minimum{x2, f2};
}

// The largest -abscissa on [lo, hi]: dense samples, then golden section around the best.
Minimum interval_minimum(const AbscissaEvaluator& ev, double lo, double hi, int samples) {
  const int k = std::max(samples, 3);
  std::vector<double> w(static_cast<std::size_t>(k));
  Minimum best;
  std::size_t at = 0;
  for (std::size_t j = 0; j < w.size(); ++j) {
    w[j] = j + 1 == w.size() ? hi : lo + (hi - lo) * static_cast<double>(j) / static_cast<double>(k - 1);
    const double a = ev.abscissa(w[j]);
    if (a < best.value) best = {w[j], a}, at = j;
  }
  const Minimum refined = golden_minimum(ev, w[at == 0 ? 0 : at - 1], w[std::min(at + 1, w.size() - 1)]);
  return refined.value < best.value ? refined : best;
}

// Rounding level of an abscissa evaluation at w: eigenvalues are backward stable, so
// their real parts are known to about eps ||A(w)|| (times a modest constant).
double abscissa_noise(const AbscissaEvaluator& ev, double w) {
  double norm = 1.0;
  for (const auto& b : ev.blocks()) norm = std::max(norm, b.at(w).norm());
  return 1e3 * kEps * norm;
}

}  // namespace

// ---------------------------------------------------------------------------------------

std::vector<Index> axis_indices(int m, int axis) {
  if (axis < 0 || axis > 2 || m < 0) throw std::invalid_argument("axis_indices: axis must be 0, 1 or 2 and m >= 0");
  std::vector<Index> idx{axis, 3 + axis, 6 + axis, 9 + axis};
  for (int j = 0; j < m; ++j) idx.push_back(12 + axis * m + j);
  return idx;
}

MatrixXd principal_submatrix(const Eigen::Ref<const MatrixXd>& M, const std::vector<Index>& indices) {
  const auto n = static_cast<Index>(indices.size());
  MatrixXd S(n, n);
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) S(i, j) = M(indices[static_cast<std::size_t>(i)], indices[static_cast<std::size_t>(j)]);
  return S;
}

std::vector<AffineFamily> drone_axis_blocks(const DroneDesign& design, double k_nominal) {
  const MatrixXd A0 = Abar_c(design, k_nominal, 0.0);
  const MatrixXd E = Abar_c_derivative(design);
  const int m = design.imodel.m;
  std::vector<int> axis_of(static_cast<std::size_t>(A0.rows()), -1);
  for (int a = 0; a < 3; ++a)
    for (Index i : axis_indices(m, a)) axis_of[static_cast<std::size_t>(i)] = a;
  for (Index i = 0; i < A0.rows(); ++i)
    for (Index j = 0; j < A0.cols(); ++j)
      if (axis_of[static_cast<std::size_t>(i)] != axis_of[static_cast<std::size_t>(j)] &&
          (A0(i, j) != 0.0 || E(i, j) != 0.0))
        return {AffineFamily{A0, E}};  // coupled axes: one block (correct, only slower)
  std::vector<AffineFamily> blocks;
  for (int a = 0; a < 3; ++a) {
    const auto idx = axis_indices(m, a);
    blocks.push_back({principal_submatrix(A0, idx), principal_submatrix(E, idx)});
  }
  return blocks;
}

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

AbscissaEvaluator drone_abscissa_evaluator(const DroneDesign& design, double k_nominal) {
  return AbscissaEvaluator(drone_axis_blocks(design, k_nominal));
}

std::vector<double> imaginary_axis_crossings(const AffineFamily& family) {
  std::vector<double> cuts = real_generalised_eigenvalues(family.A0, -family.E);
  const auto pairs = real_generalised_eigenvalues(kronecker_sum(family.A0), -kronecker_sum(family.E));
  cuts.insert(cuts.end(), pairs.begin(), pairs.end());
  std::sort(cuts.begin(), cuts.end());
  return cuts;
}

bool RobustnessSet::contains(double w) const {
  return std::any_of(intervals.begin(), intervals.end(), [w](const RobustInterval& i) { return i.lo <= w && w <= i.hi; });
}

RobustnessSet robustness_set(const AbscissaEvaluator& ev, const RobustnessOptions& o) {
  if (!(std::isfinite(o.w_min) && std::isfinite(o.w_max) && o.w_min < o.w_max))
    throw UsageError("the w search range must be finite with w-min < w-max, got [" + std::to_string(o.w_min) + ", " +
                     std::to_string(o.w_max) + "]");
  RobustnessSet set;
  set.w_min = o.w_min;
  set.w_max = o.w_max;
  std::vector<double> all;
  for (const auto& b : ev.blocks()) {
    const auto c = imaginary_axis_crossings(b);
    all.insert(all.end(), c.begin(), c.end());
  }
  set.cuts = clustered_cuts(std::move(all), o.w_min, o.w_max);

  // Pieces between consecutive breakpoints; one midpoint test decides each.
  std::vector<double> breaks{o.w_min};
  breaks.insert(breaks.end(), set.cuts.begin(), set.cuts.end());
  breaks.push_back(o.w_max);
  const std::size_t pieces = breaks.size() - 1;
  std::vector<double> mid(pieces);
  std::vector<char> hurwitz(pieces);
  for (std::size_t k = 0; k < pieces; ++k) {
    mid[k] = 0.5 * (breaks[k] + breaks[k + 1]);
    hurwitz[k] = ev.abscissa(mid[k]) < 0.0;
  }

  std::vector<RobustInterval> raw;
  for (std::size_t s = 0; s < pieces;) {
    if (!hurwitz[s]) {
      ++s;
      continue;
    }
    std::size_t e = s;
    while (e + 1 < pieces && hurwitz[e + 1]) ++e;  // merge across touching cuts
    RobustInterval iv;
    iv.lo_at_edge = s == 0;
    iv.hi_at_edge = e + 1 == pieces;
    iv.lo = iv.lo_at_edge ? o.w_min : polish_endpoint(ev, mid[s], mid[s - 1], o.endpoint_tolerance);
    iv.hi = iv.hi_at_edge ? o.w_max : polish_endpoint(ev, mid[e], mid[e + 1], o.endpoint_tolerance);
    raw.push_back(iv);
    s = e + 1;
  }

  // A gap below the tolerance is a touching point the cut clustering split: merge.
  for (const auto& iv : raw) {
    if (!set.intervals.empty() && iv.lo - set.intervals.back().hi <= o.endpoint_tolerance) {
      set.intervals.back().hi = iv.hi;
      set.intervals.back().hi_at_edge = iv.hi_at_edge;
    } else {
      set.intervals.push_back(iv);
    }
  }
  std::vector<RobustInterval> kept;
  for (auto& iv : set.intervals) {
    const Minimum best = interval_minimum(ev, iv.lo, iv.hi, o.margin_samples);
    iv.margin = -best.value;
    iv.w_at_margin = best.w;
    // Narrower than the resolution or no margin above rounding: a sliver that rounding made
    // look Hurwitz, not an interval of W.
    if (iv.hi - iv.lo >= o.endpoint_tolerance && iv.margin > abscissa_noise(ev, best.w)) kept.push_back(iv);
  }
  set.intervals = std::move(kept);
  return set;
}

// ---------------------------------------------------------------------------------------
// Network

NetworkModel prepare_network_model(const Scenario& scenario) {
  NetworkModel model;
  model.scenario = scenario;
  model.graph = analyze_graph(scenario);
  require_assumptions(model.graph);
  model.design = design_network(scenario);
  for (std::size_t i = 0; i < scenario.drones.size(); ++i) {
    model.drones.push_back(drone_abscissa_evaluator(model.design.drones[i], scenario.drones[i].k_nominal));
    const double nominal = model.drones.back().abscissa(0.0);
    if (!(nominal < 0.0))
      throw DesignError(scenario.drones[i].json_path() + ": Abar_ci(0) is not Hurwitz (abscissa " +
                        std::to_string(nominal) + ")");
  }
  model.mu_theta_bound = 1.0 / model.graph.delta_L1;
  model.mu_theta_threshold =
      mu_theta_threshold(model.graph.L1_eigenvalues, model.design.riccati, scenario.target.order);
  return model;
}

double model_theta_error_abscissa(const NetworkModel& model, double mu_theta) {
  return theta_error_abscissa(model.graph.L1_eigenvalues, model.design.riccati, model.scenario.target.order, mu_theta);
}

double model_consensus_abscissa(const NetworkModel& model, double mu_eta) {
  const double rate = model.graph.L_min_nonzero_real;
  // One drone: L = 0 has no nonzero eigenvalue, nothing to converge (and 0 * inf is nan).
  if (!std::isfinite(rate)) return -kInf;
  return -mu_eta * rate;
}

NetworkAbscissa combine_network_abscissa(std::vector<double> drone_abscissas, double theta_error, double consensus) {
  NetworkAbscissa n;
  n.drones = std::move(drone_abscissas);
  n.theta_error = theta_error;
  n.consensus = consensus;
  n.network = std::max(theta_error, consensus);
  for (double a : n.drones) n.network = std::max(n.network, a);
  // A nan anywhere (an unusable parameter value) must not read as stable.
  if (std::isnan(theta_error) || std::isnan(consensus) ||
      std::any_of(n.drones.begin(), n.drones.end(), [](double a) { return std::isnan(a); }))
    n.network = std::numeric_limits<double>::quiet_NaN();
  return n;
}

NetworkAbscissa network_abscissa(const NetworkModel& model, std::span<const double> w, double mu_eta,
                                 double mu_theta) {
  if (w.size() != model.size())
    throw std::invalid_argument("network_abscissa: expected " + std::to_string(model.size()) + " values of w");
  std::vector<double> drones(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) drones[i] = model.drones[i].abscissa(w[i]);
  return combine_network_abscissa(std::move(drones), model_theta_error_abscissa(model, mu_theta),
                                  model_consensus_abscissa(model, mu_eta));
}

Scenario with_parameters(const Scenario& scenario, std::span<const double> w, double mu_eta, double mu_theta) {
  if (w.size() != scenario.drones.size())
    throw std::invalid_argument("with_parameters: expected " + std::to_string(scenario.drones.size()) + " values of w");
  Scenario s = scenario;
  for (std::size_t i = 0; i < w.size(); ++i) s.drones[i].w = w[i];
  s.gains.mu_eta = mu_eta;
  s.gains.mu_theta = mu_theta;
  return s;
}


}  // namespace formpursuit
