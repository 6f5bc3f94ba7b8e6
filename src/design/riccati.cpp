#include "formpursuit/design/riccati.hpp"

#include <lapacke.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/exosystem.hpp"

namespace formpursuit {
namespace {

// A Hamiltonian eigenvalue pair on the imaginary axis is generically a 2 x 2 Jordan block
// (lambda and -conj(lambda) coalesce), and backward-stable QR moves such eigenvalues by about
// sqrt(eps) ||H|| ~ 1.5e-8 ||H||. Anything closer to the axis than this is treated as on it:
// the stable/unstable split is then not numerically defined.
constexpr double kAxisTol = 1e-7;

// X = U21 U11^{-1} with ||[U11; U21]|| = 1 gives ||X|| ~ 1 / sigma_min(U11), so rcond(U11)
// below 1e-12 means ||X|| beyond ~1e12: numerically no stabilising solution.
constexpr double kU11RcondTol = 1e-12;

// The residual of the target ARE must be at rounding level: its terms are O(||Theta||^2),
// and a backward-stable Schur method gives residuals of a few hundred eps relative to that.
constexpr double kTargetResidualTol = 1e-8;

// Theta's eigenvalues are well separated from 0 for n <= 10 (condition number well below 1e6),
// so a smallest eigenvalue below 1e-12 ||Theta|| can only mean loss of definiteness.
constexpr double kDefinitenessTol = 1e-12;

lapack_logical open_left_half_plane(const double* re, const double* /*im*/) { return *re < 0.0; }

std::string dims(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  return std::to_string(M.rows()) + " x " + std::to_string(M.cols());
}

void check_care_dimensions(const Eigen::Ref<const Eigen::MatrixXd>& A,
                           const Eigen::Ref<const Eigen::MatrixXd>& B,
                           const Eigen::Ref<const Eigen::MatrixXd>& Q) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n) {
    throw std::invalid_argument("solve_care: expected A n x n, B n x p, Q n x n, got A " + dims(A) +
                                ", B " + dims(B) + ", Q " + dims(Q));
  }
}

Eigen::MatrixXd hamiltonian(const Eigen::Ref<const Eigen::MatrixXd>& A,
                            const Eigen::Ref<const Eigen::MatrixXd>& B,
                            const Eigen::Ref<const Eigen::MatrixXd>& Q) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXd H(2 * n, 2 * n);
  H << A, -B * B.transpose(), -Q, -A.transpose();
  return H;
}

/// Ordered real Schur form of H: on return H holds T, U the Schur vectors with the
/// eigenvalues of Re < 0 leading, wr/wi the eigenvalues; the return value is sdim.
int ordered_schur(Eigen::MatrixXd& H, Eigen::MatrixXd& U, std::vector<double>& wr, std::vector<double>& wi) {
  const lapack_int N = static_cast<lapack_int>(H.rows());
  U.resize(N, N);
  wr.assign(N, 0.0);
  wi.assign(N, 0.0);
  lapack_int sdim = 0;
  const lapack_int info = LAPACKE_dgees(LAPACK_COL_MAJOR, 'V', 'S', open_left_half_plane, N, H.data(), N, &sdim,
                                        wr.data(), wi.data(), U.data(), N);
  if (info != 0) {
    std::ostringstream msg;
    msg << "solve_care: LAPACKE_dgees failed with info = " << info;
    if (info > 0 && info <= N) msg << " (QR iteration did not converge)";
    if (info == N + 1) msg << " (eigenvalues too close to reorder: ill-conditioned Hamiltonian)";
    if (info == N + 2) msg << " (reordering changed the eigenvalues: ill-conditioned Hamiltonian)";
    throw DesignError(msg.str());
  }
  return static_cast<int>(sdim);
}

void check_off_axis(const std::vector<double>& wr, const std::vector<double>& wi, double scale) {
  for (std::size_t k = 0; k < wr.size(); ++k) {
    if (std::abs(wr[k]) <= kAxisTol * scale) {
      std::ostringstream msg;
      msg << "solve_care: the Hamiltonian has the eigenvalue " << wr[k] << (wi[k] < 0 ? " - " : " + ")
          << std::abs(wi[k]) << "i on the imaginary axis (|Re| <= " << kAxisTol << " ||H||): no stabilising "
          << "solution exists ((A, B) not stabilisable or (Q, A) not detectable on the axis)";
      throw DesignError(msg.str());
    }
  }
}

/// X = U21 U11^{-1}, solved as U11^T X^T = U21^T by LU with partial pivoting.
Eigen::MatrixXd stable_subspace_solution(const Eigen::MatrixXd& U, Eigen::Index n) {
  const Eigen::MatrixXd U11 = U.topLeftCorner(n, n);
  const Eigen::MatrixXd U21 = U.bottomLeftCorner(n, n);
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(U11.transpose());
  const double rcond = lu.rcond();
  if (!(rcond >= kU11RcondTol)) {
    std::ostringstream msg;
    msg << "solve_care: U11 of the stable invariant subspace is singular (rcond = " << rcond << " < "
        << kU11RcondTol << "): no stabilising solution";
    throw DesignError(msg.str());
  }
  const Eigen::MatrixXd X = lu.solve(U21.transpose()).transpose();
  return 0.5 * (X + X.transpose());
}

}  // namespace

double care_residual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::MatrixXd>& B,
                     const Eigen::Ref<const Eigen::MatrixXd>& Q,
                     const Eigen::Ref<const Eigen::MatrixXd>& X) {
  check_care_dimensions(A, B, Q);
  const Eigen::MatrixXd XB = X * B;
  return (A.transpose() * X + X * A - XB * XB.transpose() + Q).norm();
}

Eigen::MatrixXd solve_care(const Eigen::Ref<const Eigen::MatrixXd>& A,
                           const Eigen::Ref<const Eigen::MatrixXd>& B,
                           const Eigen::Ref<const Eigen::MatrixXd>& Q) {
  check_care_dimensions(A, B, Q);
  const Eigen::Index n = A.rows();
  if (n == 0) return Eigen::MatrixXd(0, 0);
  Eigen::MatrixXd H = hamiltonian(A, B, Q);
  const double scale = std::max(1.0, H.norm());
  Eigen::MatrixXd U;
  std::vector<double> wr;
  std::vector<double> wi;
  const int sdim = ordered_schur(H, U, wr, wi);
  check_off_axis(wr, wi, scale);
  if (sdim != n) {
    throw DesignError("solve_care: the Hamiltonian has " + std::to_string(sdim) +
                      " eigenvalues with Re < 0, expected " + std::to_string(n) +
                      ": no stabilising solution");
  }
  return stable_subspace_solution(U, n);
}

RiccatiSolution solve_target_riccati(int order) {
  if (order < 0) throw std::invalid_argument("solve_target_riccati: order must be >= 0, got " + std::to_string(order));
  // Per axis: ups = J_{n+1}, pi = e1^T; the filter ARE is the CARE with A = ups^T, B = pi^T, Q = I.
  const Eigen::MatrixXd ups = shift_matrix(order);
  const Eigen::MatrixXd pi = Eigen::MatrixXd::Identity(1, order + 1);
  const Eigen::MatrixXd theta =
      solve_care(ups.transpose(), pi.transpose(), Eigen::MatrixXd::Identity(order + 1, order + 1));

  // Theta = theta kron I3 in the derivative-major layout of Ups = J kron I3.
  const Eigen::MatrixXd Ups = target_Ups(order);
  const Eigen::MatrixXd Pi = target_Pi(order);
  RiccatiSolution sol;
  sol.Theta = Eigen::MatrixXd::Zero(Ups.rows(), Ups.cols());
  for (int i = 0; i <= order; ++i) {
    for (int j = 0; j <= order; ++j) sol.Theta.block(3 * i, 3 * j, 3, 3).diagonal().setConstant(theta(i, j));
  }
  sol.F = sol.Theta * Pi.transpose();
  sol.residual = care_residual(Ups.transpose(), Pi.transpose(), Eigen::MatrixXd::Identity(Ups.rows(), Ups.cols()),
                               sol.Theta);
  const Eigen::VectorXd eig = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(sol.Theta, Eigen::EigenvaluesOnly).eigenvalues();
  sol.min_eigenvalue = eig.minCoeff();

  // Bounds of the ARE's terms (||Ups||_2 = ||Pi||_2 = 1): ||I||_F, 2 ||Theta||_F, ||Theta||_F^2.
  const double theta_norm = sol.Theta.norm();
  const double scale = std::sqrt(static_cast<double>(Ups.rows())) + 2.0 * theta_norm + theta_norm * theta_norm;
  if (!(sol.residual <= kTargetResidualTol * scale)) {
    std::ostringstream msg;
    msg << "solve_target_riccati: the ARE residual " << sol.residual << " exceeds " << kTargetResidualTol
        << " x " << scale << " (order " << order << ")";
    throw DesignError(msg.str());
  }
  if (!(sol.min_eigenvalue > kDefinitenessTol * eig.maxCoeff())) {
    std::ostringstream msg;
    msg << "solve_target_riccati: Theta is not positive definite (smallest eigenvalue " << sol.min_eigenvalue
        << ", order " << order << ")";
    throw DesignError(msg.str());
  }
  return sol;
}

}  // namespace formpursuit
