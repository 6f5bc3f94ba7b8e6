#include "formpursuit/certify/certification.hpp"

#include <lapacke.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <sstream>
#include <system_error>
#include <thread>

#include "formpursuit/design/closed_loop.hpp"
#include "formpursuit/core/errors.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;
using CMatrix = Eigen::MatrixXcd;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Bartels-Stewart on complex Schur forms: A S - S U = R with A = Q T Q^*, U = V W V^*.
// Column k of Y = Q^* S V solves (T - W_kk I) y_k = (Q^* R V)_k + sum_{j<k} W_jk y_j.
// Returns the smallest |T_ii - W_kk| (the separation that decides solvability).
double solve_sylvester(const Eigen::MatrixXd& A, const Eigen::MatrixXd& U, const Eigen::MatrixXd& R,
                       Eigen::MatrixXd& S) {
  Eigen::ComplexSchur<CMatrix> sa(A.cast<Complex>()), su(U.cast<Complex>());
  const CMatrix& T = sa.matrixT();
  const CMatrix& W = su.matrixT();
  const CMatrix F = sa.matrixU().adjoint() * R.cast<Complex>() * su.matrixU();
  CMatrix Y(A.rows(), U.rows());
  double separation = kInf;
  for (Eigen::Index k = 0; k < U.rows(); ++k) {
    Eigen::VectorXcd rhs = F.col(k);
    for (Eigen::Index j = 0; j < k; ++j) rhs += W(j, k) * Y.col(j);
    CMatrix Tk = T;
    Tk.diagonal().array() -= W(k, k);
    separation = std::min(separation, Tk.diagonal().cwiseAbs().minCoeff());
    Y.col(k) = Tk.triangularView<Eigen::Upper>().solve(rhs);
  }
  S = (sa.matrixU() * Y * su.matrixU().adjoint()).real();
  return separation;
}

// Greedy nearest matching of computed eigenvalues to requested poles: the largest
// relative distance |lambda - p| / |p| over the requested poles.
double placement_error(const std::vector<Complex>& eig, const DroneDesign& d) {
  std::vector<Complex> requested;
  for (const auto& axis : d.controller_poles) requested.insert(requested.end(), axis.begin(), axis.end());
  for (const auto& axis : d.observer_poles) requested.insert(requested.end(), axis.begin(), axis.end());
  std::vector<char> used(eig.size(), 0);
  double worst = 0.0;
  for (const Complex& p : requested) {
    std::size_t best = 0;
    double best_distance = kInf;
    for (std::size_t k = 0; k < eig.size(); ++k)
      if (!used[k] && std::abs(eig[k] - p) < best_distance) best_distance = std::abs(eig[k] - p), best = k;
    used[best] = 1;
    worst = std::max(worst, best_distance / std::abs(p));
  }
  return worst;
}

// Per-axis target estimator gain f (first column of theta, derivative order).
Eigen::VectorXd axis_gain(const RiccatiSolution& r, int order) {
  Eigen::VectorXd f(order + 1);
  for (int k = 0; k <= order; ++k) f(k) = r.F(3 * k, 0);
  return f;
}

// The per-axis theta-error block J - mu lambda f e_1^T for one eigenvalue lambda of L1.
CMatrix theta_block(const Eigen::VectorXd& f, Complex lambda, double mu) {
  const auto n = f.size();
  CMatrix M = CMatrix::Zero(n, n);
  for (Eigen::Index k = 0; k + 1 < n; ++k) M(k, k + 1) = 1.0;
  M.col(0) -= mu * lambda * f.cast<Complex>();
  return M;
}

// Real positive mu at which J - mu lambda f e1^T has an eigenvalue on the imaginary axis:
// then M (+) conj(M) = K0 + mu K1 is singular, a generalised eigenvalue of (K0, -K1).
std::vector<double> imaginary_axis_crossings(const Eigen::VectorXd& f, Complex lambda) {
  const auto n = f.size();
  const CMatrix A0 = theta_block(f, lambda, 0.0);
  const CMatrix E = theta_block(f, lambda, 1.0) - A0;
  const CMatrix I = CMatrix::Identity(n, n);
  auto ksum = [&](const CMatrix& X) {
    CMatrix K(n * n, n * n);
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < n; ++j) {
        K.block(i * n, j * n, n, n) = X(i, j) * I;
        if (i == j) K.block(i * n, j * n, n, n) += X.conjugate();
      }
    return K;
  };
  CMatrix K0 = ksum(A0), K1 = -ksum(E);
  const auto N = static_cast<lapack_int>(n * n);
  Eigen::VectorXcd alpha(N), beta(N);
  const lapack_int info = LAPACKE_zggev(LAPACK_COL_MAJOR, 'N', 'N', N, reinterpret_cast<lapack_complex_double*>(K0.data()), N,
                                        reinterpret_cast<lapack_complex_double*>(K1.data()), N,
                                        reinterpret_cast<lapack_complex_double*>(alpha.data()),
                                        reinterpret_cast<lapack_complex_double*>(beta.data()), nullptr, N, nullptr, N);
  if (info != 0) throw NumericalError("LAPACKE_zggev failed (info " + std::to_string(info) + ") in the mu_theta threshold");
  std::vector<double> mus;
  for (lapack_int k = 0; k < N; ++k) {
    if (std::abs(beta(k)) < 1e-300) continue;  // infinite eigenvalue: no finite crossing
    const Complex mu = alpha(k) / beta(k);
    // Crossings are real: keep those whose imaginary part is rounding (relative 1e-8).
    if (mu.real() > 1e-12 && std::abs(mu.imag()) <= 1e-8 * std::abs(mu)) mus.push_back(mu.real());
  }
  return mus;
}

std::vector<Complex> complex_eigenvalues(const CMatrix& M) {
  Eigen::ComplexEigenSolver<CMatrix> solver(M, false);
  return {solver.eigenvalues().data(), solver.eigenvalues().data() + solver.eigenvalues().size()};
}

}  // namespace

RegulatorSolution solve_regulator(const DroneDesign& design, double k_nominal, double w) {
  const Eigen::MatrixXd A = Abar_c(design, k_nominal, w);
  const Eigen::MatrixXd& U = design.leader.Ups_i;
  const auto d = U.rows();
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(A.rows(), d);
  R.bottomRows(design.controller_dim()) = design.Gin * design.leader.Pi_i;
  Eigen::MatrixXd S;
  const double separation = solve_sylvester(A, U, R, S);
  RegulatorSolution sol;
  // sigma(Abar) and sigma(Ups_i) must be disjoint; closer than 1e-10 (relative to the
  // matrix scale) the solution is meaningless: report it as not solvable.
  sol.solvable = separation > 1e-10 * std::max(1.0, A.norm());
  sol.X = S.topRows(6);
  sol.Z = S.bottomRows(design.controller_dim());
  sol.residual = (A * S - S * U - R).norm();
  sol.output_residual = (drone_C() * sol.X - design.leader.Pi_i).norm();
  return sol;
}

DroneCertificate certify_drone(const Scenario& scenario, const DroneDesign& design, std::size_t index) {
  const Drone& drone = scenario.drones[index];
  DroneCertificate c;
  c.id = drone.id;
  c.eigenvalues_nominal = sorted_eigenvalues(Abar_c(design, drone.k_nominal, 0.0));
  c.eigenvalues = sorted_eigenvalues(Abar_c(design, drone.k_nominal, drone.w));
  c.abscissa_nominal = spectral_abscissa(c.eigenvalues_nominal);
  c.abscissa = spectral_abscissa(c.eigenvalues);
  c.placement_error = placement_error(c.eigenvalues_nominal, design);
  c.regulator = solve_regulator(design, drone.k_nominal, drone.w);
  return c;
}

double theta_error_abscissa(const std::vector<Complex>& L1_eigenvalues, const RiccatiSolution& riccati,
                            int target_order, double mu_theta) {
  const Eigen::VectorXd f = axis_gain(riccati, target_order);
  double a = -kInf;
  for (const Complex& lambda : L1_eigenvalues)
    a = std::max(a, spectral_abscissa(complex_eigenvalues(theta_block(f, lambda, mu_theta))));
  return a;
}

double sampled_theta_error_radius(const std::vector<Complex>& L1_eigenvalues, const RiccatiSolution& riccati,
                                  int target_order, double mu_theta, double T) {
  const Eigen::VectorXd f = axis_gain(riccati, target_order);
  double r = 0.0;
  for (const Complex& lambda : L1_eigenvalues) {
    CMatrix M = T * theta_block(f, lambda, mu_theta);
    M += CMatrix::Identity(M.rows(), M.cols());
    for (const Complex& z : complex_eigenvalues(M)) r = std::max(r, std::abs(z));
  }
  return r;
}

double mu_theta_threshold(const std::vector<Complex>& L1_eigenvalues, const RiccatiSolution& riccati,
                          int target_order) {
  if (L1_eigenvalues.empty()) return 0.0;
  const Eigen::VectorXd f = axis_gain(riccati, target_order);
  std::vector<double> cuts;
  for (const Complex& lambda : L1_eigenvalues) {
    const auto mus = imaginary_axis_crossings(f, lambda);
    cuts.insert(cuts.end(), mus.begin(), mus.end());
  }
  std::sort(cuts.begin(), cuts.end());
  // Between consecutive crossings Hurwitz-ness is constant: test one point per piece,
  // from the unbounded piece downwards; the threshold is the lowest cut above which
  // every piece is Hurwitz.
  auto stable = [&](double mu) { return theta_error_abscissa(L1_eigenvalues, riccati, target_order, mu) < 0.0; };
  if (!stable(cuts.empty() ? 1.0 : 2.0 * cuts.back() + 1.0)) return kInf;
  for (std::size_t k = cuts.size(); k-- > 0;) {
    const double below = k == 0 ? 0.5 * cuts[0] : 0.5 * (cuts[k - 1] + cuts[k]);
    if (!stable(below)) return cuts[k];
  }
  return 0.0;
}

bool NetworkCertificate::all_robust() const {
  return std::all_of(drones.begin(), drones.end(), [](const DroneCertificate& d) { return d.robust(); });
}

NetworkCertificate certify_network(const Scenario& scenario, unsigned threads) {
  NetworkCertificate net;
  net.graph = analyze_graph(scenario);
  require_assumptions(net.graph);
  net.design = design_network(scenario);
  const int order = scenario.target.order;
  net.drones.resize(scenario.drones.size());
  // Drone i's certificate goes into its own slot: the result does not depend on the thread
  // count or the schedule, and the first failure by drone index is the one reported.
  parallel_for_index(scenario.drones.size(), threads, [&](std::size_t i) {
    net.drones[i] = certify_drone(scenario, net.design.drones[i], i);
    if (net.drones[i].abscissa_nominal >= 0.0)
      throw DesignError(scenario.drones[i].json_path() + ": Abar_ci(0) is not Hurwitz (abscissa " +
                        std::to_string(net.drones[i].abscissa_nominal) + ")");
  });
  const double mu = scenario.gains.mu_theta;
  net.mu_theta_bound = 1.0 / net.graph.delta_L1;
  net.mu_theta_threshold = mu_theta_threshold(net.graph.L1_eigenvalues, net.design.riccati, order);
  net.theta_error_abscissa = theta_error_abscissa(net.graph.L1_eigenvalues, net.design.riccati, order, mu);
  if (net.theta_error_abscissa >= 0.0) {
    std::ostringstream os;
    os << "gains.mu_theta = " << mu << ": I kron Ups - mu_theta L1 kron F Pi is not Hurwitz (abscissa "
       << net.theta_error_abscissa << "); the exact threshold is mu_theta > " << net.mu_theta_threshold;
    throw DesignError(os.str());
  }
  if (mu <= net.mu_theta_bound) {
    std::ostringstream os;
    os << "mu_theta = " << mu << " is below the sufficient bound 1/delta(L1) = " << net.mu_theta_bound
       << " but the theta-error matrix is still Hurwitz (exact threshold " << net.mu_theta_threshold << ")";
    net.warnings.push_back(os.str());
  }
  net.consensus_abscissa = -scenario.gains.mu_eta * net.graph.L_min_nonzero_real;
  net.network_abscissa = std::max(net.theta_error_abscissa, net.consensus_abscissa);
  for (const auto& d : net.drones) net.network_abscissa = std::max(net.network_abscissa, d.abscissa);
  for (std::size_t i = 0; i < scenario.drones.size(); ++i) {
    const Eigen::Vector3d eta_bar0 = scenario.eta.value(i, 3) - scenario.drones[i].p0;
    net.consensus_bias += net.graph.nu(static_cast<Eigen::Index>(i)) * eta_bar0;
  }
  return net;
}

}  // namespace formpursuit
