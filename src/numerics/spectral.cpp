#include "formpursuit/numerics/spectral.hpp"

#include <lapacke.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "formpursuit/core/errors.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;
constexpr double kInf = std::numeric_limits<double>::infinity();

bool eigen_order(Complex a, Complex b) { return a.real() != b.real() ? a.real() > b.real() : a.imag() < b.imag(); }

// Eigen's solvers do not accept an empty matrix: no modes, no eigenvalues.
std::vector<Complex> real_eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  if (M.rows() == 0) return {};
  Eigen::EigenSolver<Eigen::MatrixXd> solver(M, false);
  if (solver.info() != Eigen::Success) throw NumericalError("eigenvalue computation did not converge");
  return {solver.eigenvalues().data(), solver.eigenvalues().data() + solver.eigenvalues().size()};
}

}  // namespace

double spectral_abscissa(const std::vector<Complex>& eigenvalues) {
  double a = -kInf;
  for (const auto& l : eigenvalues) a = std::max(a, l.real());
  return a;
}

std::vector<Complex> sorted_eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  std::vector<Complex> eig = real_eigenvalues(M);
  sort_eigenvalues(eig);
  return eig;
}

void sort_eigenvalues(std::vector<Complex>& eigenvalues) { std::sort(eigenvalues.begin(), eigenvalues.end(), eigen_order); }

std::vector<Complex> complex_eigenvalues(const Eigen::Ref<const Eigen::MatrixXcd>& M) {
  if (M.rows() == 0) return {};
  Eigen::ComplexEigenSolver<Eigen::MatrixXcd> solver(M, false);
  if (solver.info() != Eigen::Success) throw NumericalError("complex eigenvalue computation did not converge");
  return {solver.eigenvalues().data(), solver.eigenvalues().data() + solver.eigenvalues().size()};
}

double matrix_abscissa(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  return spectral_abscissa(real_eigenvalues(M));
}

double spectral_radius(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  double r = 0.0;
  for (const Complex& l : real_eigenvalues(M)) r = std::max(r, std::abs(l));
  return r;
}

double smallest_singular_value(const Eigen::Ref<const Eigen::MatrixXcd>& M) {
  const Eigen::Index m = M.rows(), n = M.cols(), k = std::min(m, n);
  if (k == 0) return 0.0;
  if (!M.allFinite()) throw NumericalError("smallest singular value: the matrix has a non-finite entry");
  Eigen::MatrixXcd a = M;  // zgesvd overwrites its input
  std::vector<double> s(static_cast<std::size_t>(k)), superb(static_cast<std::size_t>(std::max<Eigen::Index>(k - 1, 1)));
  lapack_complex_double unused{};  // no singular vectors (jobu = jobvt = 'N')
  const lapack_int info = LAPACKE_zgesvd(LAPACK_COL_MAJOR, 'N', 'N', static_cast<lapack_int>(m), static_cast<lapack_int>(n),
                                         reinterpret_cast<lapack_complex_double*>(a.data()), static_cast<lapack_int>(m),
                                         s.data(), &unused, 1, &unused, 1, superb.data());
  if (info != 0)
    throw NumericalError("smallest singular value: LAPACKE_zgesvd failed (info " + std::to_string(info) + ") on a " +
                         std::to_string(m) + " x " + std::to_string(n) + " matrix");
  return s.back();  // descending
}

double max_abscissa(std::span<const double> abscissas) {
  double a = -kInf;
  for (double x : abscissas) {
    if (std::isnan(x)) return std::numeric_limits<double>::quiet_NaN();
    a = std::max(a, x);
  }
  return a;
}

}  // namespace formpursuit
