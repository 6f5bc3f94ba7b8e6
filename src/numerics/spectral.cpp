#include "formpursuit/numerics/spectral.hpp"

#include <algorithm>
#include <limits>

#include "formpursuit/core/errors.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;
constexpr double kInf = std::numeric_limits<double>::infinity();

bool eigen_order(Complex a, Complex b) { return a.real() != b.real() ? a.real() > b.real() : a.imag() < b.imag(); }

}  // namespace

double spectral_abscissa(const std::vector<Complex>& eigenvalues) {
  double a = -kInf;
  for (const auto& l : eigenvalues) a = std::max(a, l.real());
  return a;
}

std::vector<Complex> sorted_eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  Eigen::EigenSolver<Eigen::MatrixXd> solver(M, false);
  if (solver.info() != Eigen::Success) throw NumericalError("eigenvalue computation did not converge");
  std::vector<Complex> eig(solver.eigenvalues().data(), solver.eigenvalues().data() + solver.eigenvalues().size());
  std::sort(eig.begin(), eig.end(), eigen_order);
  return eig;
}

}  // namespace formpursuit
