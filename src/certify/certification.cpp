#include "formpursuit/certify/certification.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "formpursuit/design/closed_loop.hpp"
#include "formpursuit/design/lag.hpp"
#include "formpursuit/model/lag.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/numerics/affine_family.hpp"
#include "formpursuit/numerics/sylvester.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;
using CMatrix = Eigen::MatrixXcd;
constexpr double kInf = std::numeric_limits<double>::infinity();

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

// The per-axis theta-error block J - c f e_1^T, c = mu lambda for one eigenvalue lambda of L1.
CMatrix theta_block(const Eigen::VectorXd& f, Complex c) {
  const auto n = f.size();
  CMatrix M = CMatrix::Zero(n, n);
  for (Eigen::Index k = 0; k + 1 < n; ++k) M(k, k + 1) = 1.0;
  M.col(0) -= c * f.cast<Complex>();
  return M;
}

// Up to |c| max_k |f_k| = 1e6 the block's eigenvalues come from the block itself: a
// backward-stable eigen-solver errs by ~eps ||M|| <= 2.2e-16 * 1e6 ~ 2e-10 absolutely, far
// below the slow roots' distance to the axis (e.g. 0.577 for the ramp target). Beyond it that
// absolute error grows with |c| (mu_theta 1e16 moves the slow root -0.577 by ~2) and the
// closed form below takes over.
constexpr double kDirectBlockLimit = 1e6;

// Newton's iteration on the scaled fast root converges quadratically from -f_0; the loop
// stops when the step falls to a few ulps of the root (in practice after 2-5 steps).
constexpr int kNewtonSteps = 60;

/// sigma(J - c f e_1^T) for an (n+1)-vector f (f_0 > 0 in the large regime), exactly in closed
/// form. The characteristic polynomial is chi(s) = s^(n+1) + c q(s), q(s) = f_0 s^n + f_1
/// s^(n-1) + ... + f_n (expand det(sI - J + c f e_1^T) by the matrix determinant lemma:
/// e_1^T (sI - J)^(-1) f = sum_k f_k s^(-k-1)). For |c| max|f| <= kDirectBlockLimit the
/// eigenvalues of the block itself are returned (unchanged from before). For larger |c| one root
/// is fast, r ~ -c f_0, and n are slow, tending to the zeros of q: in t = s / c,
/// chi(c t) / c^(n+1) = P(t) = t^(n+1) + f_0 t^n + (f_1 / c) t^(n-1) + ... + f_n / c^n, whose
/// root t* near -f_0 is simple and well conditioned (Newton from -f_0; r = c t*). Dividing it out
/// of chi(s) / c = s^(n+1) / c + q(s) = (s - r) h(s) by backward (constant-term-first)
/// deflation, stable for the largest root, gives h~ = -r h with h~_0 = f_n and
/// h~_k = f_(n-k) + h~_(k-1) / r (k = 1 .. n), a polynomial with coefficients of the size of
/// f's whose roots (the companion eigenvalues) are the slow roots to relative accuracy,
/// however large |c|: as |c| -> inf, h~ -> q.
/// @throws DesignError if |c| max|f| or the fast root overflow the double range.
std::vector<Complex> theta_block_eigenvalues(const Eigen::VectorXd& f, Complex c) {
  const double scale = std::abs(c) * f.cwiseAbs().maxCoeff();
  if (!(scale <= kDirectBlockLimit)) {
    if (!std::isfinite(scale)) throw std::overflow_error("mu_theta |lambda| max|f| overflows the double range");
  } else {
    return complex_eigenvalues(theta_block(f, c));
  }
  const Eigen::Index n = f.size() - 1;
  if (n == 0) return {-c * f(0)};
  if (!(f(0) > 0.0)) throw std::logic_error("theta_block_eigenvalues: f_0 must be > 0");
  // P(t) = t^(n+1) + sum_k a_k t^(n-k), a_k = f_k / c^k.
  std::vector<Complex> a(static_cast<std::size_t>(n + 1));
  Complex inverse_power(1.0, 0.0);
  for (Eigen::Index k = 0; k <= n; ++k) {
    a[static_cast<std::size_t>(k)] = f(k) * inverse_power;
    inverse_power /= c;
  }
  Complex t(-f(0), 0.0);
  for (int step = 0; step < kNewtonSteps; ++step) {
    Complex p(1.0, 0.0), dp(0.0, 0.0);  // Horner on t^(n+1) + a_0 t^n + ... + a_n
    for (Eigen::Index k = 0; k <= n; ++k) {
      dp = dp * t + p;
      p = p * t + a[static_cast<std::size_t>(k)];
    }
    const Complex dt = p / dp;
    t -= dt;
    if (!(std::abs(dt) > 4.0 * std::numeric_limits<double>::epsilon() * std::abs(t))) break;
  }
  const Complex r = c * t;
  if (!std::isfinite(r.real()) || !std::isfinite(r.imag()))
    throw std::overflow_error("the fast theta-error root mu_theta lambda f_0 overflows the double range");
  // h~_k, k = 0 .. n (coefficient of s^k).
  std::vector<Complex> h(static_cast<std::size_t>(n + 1));
  h[0] = f(n);
  for (Eigen::Index k = 1; k <= n; ++k) h[static_cast<std::size_t>(k)] = f(n - k) + h[static_cast<std::size_t>(k - 1)] / r;
  std::vector<Complex> roots{r};
  const Complex lead = h[static_cast<std::size_t>(n)];
  if (n == 1) {
    roots.push_back(-h[0] / lead);
  } else {
    CMatrix companion = CMatrix::Zero(n, n);  // first row -h~_(n-1..0) / h~_n, subdiagonal ones
    for (Eigen::Index j = 0; j < n; ++j) companion(0, j) = -h[static_cast<std::size_t>(n - 1 - j)] / lead;
    for (Eigen::Index j = 1; j < n; ++j) companion(j, j - 1) = 1.0;
    for (const Complex& z : complex_eigenvalues(companion)) roots.push_back(z);
  }
  return roots;
}

/// theta_block_eigenvalues with the overflow reported as a design error naming the gain.
std::vector<Complex> checked_block_eigenvalues(const Eigen::VectorXd& f, Complex lambda, double mu) {
  try {
    return theta_block_eigenvalues(f, mu * lambda);
  } catch (const std::overflow_error& e) {
    throw DesignError("gains.mu_theta = " + format_shortest(mu) + " with the eigenvalue " + format_complex(lambda) +
                      " of L1 (set by the edge weights): " + e.what() +
                      "; the theta-error spectrum cannot be computed (mu_theta |lambda| must stay below about 1e300)");
  }
}

// Real positive mu at which J - mu lambda f e1^T has an eigenvalue on the imaginary axis. Only
// c = mu lambda enters, so the crossings rho of the family in rho = mu |lambda| are computed for
// the unit lambda / |lambda| (entries of order f, whatever the edge weights: a weight of 1e300
// would otherwise put 1e300 into the pencil) and mu = rho / |lambda|. mu = 0, where the block
// is the nilpotent J, bounds the domain mu_theta > 0 and is not a crossing inside it.
std::vector<double> positive_crossings(const Eigen::VectorXd& f, Complex lambda) {
  const double modulus = std::abs(lambda);
  const Complex unit = lambda / modulus;
  const CMatrix A0 = theta_block(f, Complex(0.0, 0.0));
  const CMatrix E = theta_block(f, unit) - A0;
  std::vector<double> mus;
  for (double rho : imaginary_axis_crossings(ComplexAffineFamily{A0, E}))
    if (rho > 1e-12) mus.push_back(rho / modulus);
  return mus;
}

}  // namespace

namespace {

/// The regulator equations at A = Abar_ci(w, tau) (solve_regulator). `eigenvalues`, if given,
/// receives sigma(A) sorted (sorted_eigenvalues' order): read from the real Schur form the
/// Sylvester solver computed (the same bits as sorted_eigenvalues(A): SylvesterSolution::
/// eigenvalues_A), so that certify_drone does not compute a second Schur form of A; computed
/// by sorted_eigenvalues(A) if the solver fell back to the complex method.
/// @throws NumericalError (from sorted_eigenvalues) if no Schur iteration converges.
RegulatorSolution regulator_at(const DroneDesign& design, const Eigen::MatrixXd& A, std::vector<Complex>* eigenvalues,
                               SylvesterMethod method = SylvesterMethod::schur) {
  const int nz = design.controller_dim();
  const Eigen::MatrixXd& U = design.leader.Ups_i;
  const auto d = U.rows();
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(A.rows(), d);
  R.middleRows(6, nz) = design.Gin * design.leader.Pi_i;
  SylvesterSolution S = solve_sylvester(A, U, R, method);
  if (eigenvalues) {
    if (S.eigenvalues_A.empty()) {
      *eigenvalues = sorted_eigenvalues(A);
    } else {
      *eigenvalues = std::move(S.eigenvalues_A);
      sort_eigenvalues(*eigenvalues);
    }
  }
  RegulatorSolution sol;
  // sigma(Abar) and sigma(Ups_i) must be disjoint; closer than 1e-10 (relative to the
  // matrix scale) the solution is meaningless: report it as not solvable.
  sol.solvable = S.separation > 1e-10 * std::max(1.0, A.norm());
  sol.X = S.S.topRows(6);
  sol.Z = S.S.middleRows(6, nz);
  sol.Xa = S.S.bottomRows(A.rows() - 6 - nz);
  sol.residual = S.residual;
  sol.output_residual = (drone_C() * sol.X - design.leader.Pi_i).norm();
  return sol;
}

}  // namespace

RegulatorSolution solve_regulator(const DroneDesign& design, double k_nominal, double w, double tau,
                                  SylvesterMethod method) {
  return regulator_at(design, Abar_c_lag(design, k_nominal, w, tau), nullptr, method);
}

NominalDroneCertificate certify_drone_nominal(const DroneDesign& design, double k_nominal) {
  NominalDroneCertificate n;
  n.k_nominal = k_nominal;
  n.eigenvalues_nominal = sorted_eigenvalues(Abar_c(design, k_nominal, 0.0));
  n.abscissa_nominal = spectral_abscissa(n.eigenvalues_nominal);
  n.placement_error = placement_error(n.eigenvalues_nominal, design);
  return n;
}

DroneCertificate certify_drone(const Scenario& scenario, const DroneDesign& design, std::size_t index,
                               const NominalDroneCertificate& nominal) {
  const Drone& drone = scenario.drones[index];
  // Exact comparison: the nominal part is of this k_i* or of another design point.
  if (!(nominal.k_nominal == drone.k_nominal))
    throw std::invalid_argument("certify_drone: the nominal certificate is of another k_nominal");
  DroneCertificate c;
  c.id = drone.id;
  c.tau = drone_lag(scenario, index);
  c.eigenvalues_nominal = nominal.eigenvalues_nominal;
  // One real Schur form of Abar_ci(w_i, tau_i) gives both its eigenvalues and the regulator
  // equations' solution (regulator_at).
  c.regulator = regulator_at(design, Abar_c_lag(design, drone.k_nominal, drone.w, c.tau), &c.eigenvalues);
  c.abscissa_nominal = nominal.abscissa_nominal;
  c.abscissa = spectral_abscissa(c.eigenvalues);
  c.placement_error = nominal.placement_error;
  return c;
}

DroneCertificate certify_drone(const Scenario& scenario, const DroneDesign& design, std::size_t index) {
  return certify_drone(scenario, design, index, certify_drone_nominal(design, scenario.drones[index].k_nominal));
}

double theta_error_abscissa(const std::vector<Complex>& L1_eigenvalues, const RiccatiSolution& riccati,
                            int target_order, double mu_theta) {
  const Eigen::VectorXd f = axis_gain(riccati, target_order);
  double a = -kInf;
  for (const Complex& lambda : L1_eigenvalues)
    a = std::max(a, spectral_abscissa(checked_block_eigenvalues(f, lambda, mu_theta)));
  return a;
}

double sampled_theta_error_radius(const std::vector<Complex>& L1_eigenvalues, const RiccatiSolution& riccati,
                                  int target_order, double mu_theta, double T) {
  const Eigen::VectorXd f = axis_gain(riccati, target_order);
  double r = 0.0;
  for (const Complex& lambda : L1_eigenvalues) {
    CMatrix M = T * theta_block(f, mu_theta * lambda);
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
    const auto mus = positive_crossings(f, lambda);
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

void require_nominal_hurwitz(const Drone& drone, double abscissa_nominal) {
  if (!is_hurwitz(abscissa_nominal))
    throw DesignError(drone.json_path() + ": Abar_ci(0) is not Hurwitz (abscissa " + format_significant(abscissa_nominal) +
                      ")");
}

bool riccati_residual_ok(const RiccatiSolution& r) { return r.residual < kNominalResidualTolerance; }

bool theta_positive_definite(const RiccatiSolution& r) { return r.min_eigenvalue > 0.0; }

bool placement_ok(const DroneCertificate& d) { return d.placement_error < kPlacementTolerance; }

bool regulator_residual_ok(const DroneCertificate& d, const DroneDesign& design) {
  return d.regulator.solvable && d.regulator.residual < kNominalResidualTolerance * std::max(1.0, design.Gin.norm());
}

bool output_residual_ok(const DroneCertificate& d) {
  return d.regulator.solvable && d.regulator.output_residual < kNominalResidualTolerance;
}

bool NetworkCertificate::all_robust() const {
  return certified() && std::all_of(drones.begin(), drones.end(), [](const DroneCertificate& d) { return d.robust(); });
}

std::vector<std::string> NetworkCertificate::nominal_failures() const {
  const auto g = [](double x) {
    std::ostringstream os;
    os << x;  // 6 significant digits, as the report
    return os.str();
  };
  std::vector<std::string> out;
  const RiccatiSolution& r = design.riccati;
  if (!riccati_residual_ok(r))
    out.push_back("ARE residual " + g(r.residual) + " (tolerance " + g(kNominalResidualTolerance) + ")");
  if (!theta_positive_definite(r)) out.push_back("Theta not positive definite (min eigenvalue " + g(r.min_eigenvalue) + ")");
  if (!(theta_error_abscissa < 0.0))
    out.push_back("theta-error matrix not Hurwitz (abscissa " + g(theta_error_abscissa) + ")");
  for (std::size_t i = 0; i < drones.size(); ++i) {
    const DroneCertificate& d = drones[i];
    const std::string who = "drone " + std::to_string(d.id) + ": ";
    if (!placement_ok(d))
      out.push_back(who + "Abar_ci(0) eigenvalues differ from the requested poles by " + g(d.placement_error) +
                    " (relative; tolerance " + g(kPlacementTolerance) + ")");
    if (!is_hurwitz(d.abscissa_nominal)) out.push_back(who + "Abar_ci(0) not Hurwitz (abscissa " + g(d.abscissa_nominal) + ")");
    if (i < design.drones.size() && !regulator_residual_ok(d, design.drones[i]))
      out.push_back(who + (d.regulator.solvable ? "regulator equations residual " + g(d.regulator.residual)
                                                : std::string("regulator equations not solvable")));
    if (d.regulator.solvable && !output_residual_ok(d))
      out.push_back(who + "output residual ||C X - Pi_i||_F " + g(d.regulator.output_residual));
  }
  return out;
}

void require_certified(const NetworkCertificate& certificate, const std::string& what) {
  const std::vector<std::string> failures = certificate.nominal_failures();
  if (failures.empty()) return;
  std::string message = "the nominal design is not certified: " + std::to_string(failures.size()) +
                        (failures.size() == 1 ? " check fails: " : " checks fail: ");
  const std::size_t shown = std::min<std::size_t>(failures.size(), 4);
  for (std::size_t k = 0; k < shown; ++k) message += (k ? "; " : "") + failures[k];
  if (failures.size() > shown) message += "; and " + std::to_string(failures.size() - shown) + " more";
  if (!what.empty()) message += " (" + what + ")";
  throw DesignError(message);
}

NetworkCertificate certify_network(const Scenario& scenario, unsigned threads) {
  GraphAnalysis graph = analyze_graph(scenario);
  require_assumptions(graph);  // before the design: a failed assumption is the first finding
  NetworkDesign design = design_network(scenario);
  return certify_network(scenario, std::move(graph), std::move(design), threads);
}

namespace {

/// certify_network's body; `nominal` null: each drone's nominal part and the mu_theta
/// threshold are computed here (in the drone's own slot, as before), else taken from it.
NetworkCertificate certify_network_with(const Scenario& scenario, GraphAnalysis graph, NetworkDesign design,
                                        const NominalCertificate* nominal, unsigned threads) {
  NetworkCertificate net;
  net.graph = std::move(graph);
  require_assumptions(net.graph);
  net.design = std::move(design);
  const int order = scenario.target.order;
  if (nominal && (nominal->drones.size() != scenario.drones.size() || nominal->target_order != order))
    throw std::invalid_argument("certify_network: the nominal certificate is of another scenario");
  net.drones.resize(scenario.drones.size());
  // Drone i's certificate goes into its own slot: the result does not depend on the thread
  // count or the schedule, and the first failure by drone index is the one reported.
  parallel_for_index(scenario.drones.size(), threads, [&](std::size_t i) {
    net.drones[i] = nominal ? certify_drone(scenario, net.design.drones[i], i, nominal->drones[i])
                            : certify_drone(scenario, net.design.drones[i], i);
    require_nominal_hurwitz(scenario.drones[i], net.drones[i].abscissa_nominal);
  });
  const double mu = scenario.gains.mu_theta;
  net.mu_theta_bound = 1.0 / net.graph.delta_L1;
  net.mu_theta_threshold = nominal ? nominal->mu_theta_threshold
                                   : mu_theta_threshold(net.graph.L1_eigenvalues, net.design.riccati, order);
  net.theta_error_abscissa = theta_error_abscissa(net.graph.L1_eigenvalues, net.design.riccati, order, mu);
  if (!(net.theta_error_abscissa < 0.0)) {
    std::ostringstream os;
    os << "gains.mu_theta = " << format_shortest(mu) << ": I kron Ups - mu_theta L1 kron F Pi is not Hurwitz (abscissa "
       << format_significant(net.theta_error_abscissa) << "); ";
    if (std::isfinite(net.mu_theta_threshold))
      os << "the exact threshold is mu_theta > " << format_significant(net.mu_theta_threshold);
    else
      os << "no mu_theta makes it Hurwitz";
    throw DesignError(os.str());
  }
  if (mu <= net.mu_theta_bound) {
    std::ostringstream os;
    os << "mu_theta = " << format_shortest(mu) << " is below the sufficient bound 1/delta(L1) = "
       << format_significant(net.mu_theta_bound) << " but the theta-error matrix is still Hurwitz (exact threshold "
       << format_significant(net.mu_theta_threshold) << ")";
    net.warnings.push_back(os.str());
  }
  net.consensus_abscissa = consensus_abscissa(net.graph, scenario.gains.mu_eta);
  std::vector<double> blocks{net.theta_error_abscissa, net.consensus_abscissa};
  for (const auto& d : net.drones) blocks.push_back(d.abscissa);
  net.network_abscissa = max_abscissa(blocks);
  net.consensus_bias = consensus_bias(net.graph, scenario);
  return net;
}

}  // namespace

NetworkCertificate certify_network(const Scenario& scenario, GraphAnalysis graph, NetworkDesign design,
                                   unsigned threads) {
  return certify_network_with(scenario, std::move(graph), std::move(design), nullptr, threads);
}

NominalCertificate certify_nominal(const Scenario& scenario, const GraphAnalysis& graph, const NetworkDesign& design) {
  NominalCertificate n;
  n.target_order = scenario.target.order;
  for (std::size_t i = 0; i < scenario.drones.size() && i < design.drones.size(); ++i)
    n.drones.push_back(certify_drone_nominal(design.drones[i], scenario.drones[i].k_nominal));
  n.mu_theta_threshold = mu_theta_threshold(graph.L1_eigenvalues, design.riccati, n.target_order);
  return n;
}

NetworkCertificate certify_network(const Scenario& scenario, GraphAnalysis graph, NetworkDesign design,
                                   const NominalCertificate& nominal, unsigned threads) {
  return certify_network_with(scenario, std::move(graph), std::move(design), &nominal, threads);
}

}  // namespace formpursuit
