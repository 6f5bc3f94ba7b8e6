#pragma once
/// @file
/// Certification: the checks that make the design trustworthy, per drone (eigenvalues,
/// regulator equations, output residual) and for the network (theta-error matrix, bias).

#include <Eigen/Dense>
#include <complex>
#include <functional>
#include <vector>

#include "formpursuit/core/parallel.hpp"
#include "formpursuit/design/design.hpp"
#include "formpursuit/numerics/spectral.hpp"
#include "formpursuit/numerics/sylvester.hpp"
#include "formpursuit/network/graph.hpp"

namespace formpursuit {

/// Solution of the regulator equations Abar [X; Z] - [X; Z] Ups_i = [0; Gin Pi_i]; with an
/// inner-loop lag (design/lag.hpp) Abar = Abar_ci(w, tau) and the unknown is [X; Z; Xa], the
/// a rows' right-hand side being 0 (a_i = Xa varpi_i in the steady state).
struct RegulatorSolution {
  Eigen::MatrixXd X;            ///< 6 x d
  Eigen::MatrixXd Z;            ///< (6 + 3m) x d
  Eigen::MatrixXd Xa;           ///< 3 x d with a lag, 0 x d without
  double residual{0.0};         ///< Frobenius norm of the Sylvester residual
  double output_residual{0.0};  ///< ||C X - Pi_i||_F
  bool solvable{true};          ///< false when sigma(Abar) meets sigma(Ups_i)
};

/// Solves the regulator equations for drone design `design` at damping k* + w and lag tau
/// (0: none, Abar_ci(w) of section 6), by `method` (the real Schur Bartels-Stewart solve by
/// default; complex_schur is the method of the reports before it, kept for comparison).
RegulatorSolution solve_regulator(const DroneDesign& design, double k_nominal, double w, double tau = 0.0,
                                  SylvesterMethod method = SylvesterMethod::schur);

struct DroneCertificate {
  int id{0};
  std::vector<std::complex<double>> eigenvalues_nominal;  ///< of Abar_ci(0)
  std::vector<std::complex<double>> eigenvalues;          ///< of Abar_ci(w_i) (Abar_ci(w_i, tau_i) with a lag)
  double tau{0.0};  ///< the drone's inner-loop lag tau_i (model/lag.hpp); 0: none
  double abscissa_nominal{0.0};
  double abscissa{0.0};
  double placement_error{0.0};  ///< max relative distance of eigenvalues_nominal to the requested poles
  RegulatorSolution regulator;
  bool robust() const { return is_hurwitz(abscissa); }
};

/// The nominal design's guarantee (model.md section 6): Abar_ci(0) must be Hurwitz. One check
/// for every stage that certifies (analyze, robust, sweep, montecarlo, simulate).
/// @throws DesignError "<drone>: Abar_ci(0) is not Hurwitz (abscissa a)" unless abscissa_nominal
///         < 0 (a NaN abscissa fails too).
void require_nominal_hurwitz(const Drone& drone, double abscissa_nominal);

DroneCertificate certify_drone(const Scenario& scenario, const DroneDesign& design, std::size_t index);

/// The part of a drone's certificate that depends on its design and k_i* alone: the
/// eigenvalues of Abar_ci(0) (w = 0, no lag), their abscissa and the placement error. A
/// parameter variant (other w_i, tau_i, mu_eta, mu_theta: a Monte-Carlo sample, a sweep
/// point) does not change it, so a batch computes it once (NominalCertificate).
struct NominalDroneCertificate {
  double k_nominal{0.0};  ///< the k_i* it was computed for
  std::vector<std::complex<double>> eigenvalues_nominal;  ///< of Abar_ci(0), sorted
  double abscissa_nominal{0.0};
  double placement_error{0.0};
};

/// The nominal part of drone `design`'s certificate at k_i* = k_nominal (the same values
/// certify_drone stores).
NominalDroneCertificate certify_drone_nominal(const DroneDesign& design, double k_nominal);

/// certify_drone with its nominal part given (certify_drone_nominal of this design and the
/// drone's k_i*): only Abar_ci(w_i, tau_i)'s eigenvalues and the regulator equations are
/// computed. Bit-identical to certify_drone.
/// @throws std::invalid_argument if `nominal` was computed for another k_i*.
DroneCertificate certify_drone(const Scenario& scenario, const DroneDesign& design, std::size_t index,
                               const NominalDroneCertificate& nominal);

/// Abscissa of I kron Ups - mu_theta L1 kron F Pi, exactly: max over lambda in sigma(L1) of
/// the abscissa of the per-axis block J - mu_theta lambda f pi ((n+1) square, complex).
double theta_error_abscissa(const std::vector<std::complex<double>>& L1_eigenvalues,
                            const RiccatiSolution& riccati, int target_order, double mu_theta);

/// Spectral radius of I + T (I kron Ups - mu_theta L1 kron F Pi), the theta-error map of the
/// Euler-sampled estimators, exactly and without an N x N object: max over lambda in sigma(L1)
/// of the radius of the per-axis block I + T (J - mu_theta lambda f pi). 0 without blind drones.
double sampled_theta_error_radius(const std::vector<std::complex<double>>& L1_eigenvalues,
                                  const RiccatiSolution& riccati, int target_order, double mu_theta, double T);

/// Exact threshold: the infimum of mu* such that every mu_theta > mu* makes the theta-error
/// matrix Hurwitz (0 when every mu_theta > 0 works, +inf when none beyond a point does).
double mu_theta_threshold(const std::vector<std::complex<double>>& L1_eigenvalues,
                          const RiccatiSolution& riccati, int target_order);

/// Tolerances of the nominal checks (docs/report.md says why each is what it is): residuals of
/// equations solved to machine precision, and the relative eigenvalue error of the placement.
inline constexpr double kNominalResidualTolerance = 1e-9;
inline constexpr double kPlacementTolerance = 1e-8;

/// The nominal checks one by one, the PASS/FAIL lines of the report: ||ARE residual||_F <
/// 1e-9; Theta > 0 (smallest eigenvalue); the eigenvalues of Abar_ci(0) within 1e-8 (relative)
/// of the requested poles; the regulator equations solvable with residual < 1e-9 max(1,
/// ||Gin||_F); ||C X - Pi_i||_F < 1e-9.
bool riccati_residual_ok(const RiccatiSolution& riccati);
bool theta_positive_definite(const RiccatiSolution& riccati);
bool placement_ok(const DroneCertificate& drone);
bool regulator_residual_ok(const DroneCertificate& drone, const DroneDesign& design);
bool output_residual_ok(const DroneCertificate& drone);

/// Everything `analyze` reports.
struct NetworkCertificate {
  GraphAnalysis graph;
  NetworkDesign design;
  std::vector<DroneCertificate> drones;
  double mu_theta_bound{0.0};      ///< sufficient bound 1 / delta(L1)
  double mu_theta_threshold{0.0};  ///< exact threshold
  double theta_error_abscissa{0.0};
  double consensus_abscissa{0.0};  ///< -mu_eta * smallest nonzero real part of sigma(L)
  double network_abscissa{0.0};
  Eigen::Vector3d consensus_bias{Eigen::Vector3d::Zero()};  ///< eta_c* predicted
  std::vector<std::string> warnings;
  /// Every drone's w_i lies in its W_i and the design is certified(): false whenever the
  /// nominal design failed, even if every Abar_ci(w_i) happens to be Hurwitz.
  bool all_robust() const;
  /// The failing nominal checks (extensions.md section 2), one text each naming the check, the
  /// drone and the value ("drone 4: Abar_ci(0) eigenvalues differ from the requested poles by
  /// 1.67 (relative; tolerance 1e-08)"): the ARE residual, Theta positive definite, per drone
  /// the placement error, Abar_ci(0) Hurwitz and the regulator and output residuals, and the
  /// theta-error matrix Hurwitz. A w_i outside W_i is not among them: that is a finding.
  std::vector<std::string> nominal_failures() const;
  /// The one decision "certified or not" for analyze (exit 4), simulate (refused without
  /// --force, else labelled UNCERTIFIED), the batch commands and the Python package:
  /// nominal_failures() is empty.
  bool certified() const { return nominal_failures().empty(); }
};

/// @throws DesignError "the nominal design is not certified: <n> check(s) fail: <first
///         failures>" unless certificate.certified(); `what` names the refusing stage
///         ("simulate refuses it (--force runs it anyway, labelled UNCERTIFIED)").
void require_certified(const NetworkCertificate& certificate, const std::string& what = "");

/// Runs the whole analysis: graph (Assumptions required), design, per-drone and network
/// certification. The per-drone certificates (certify_drone) are computed by
/// min(worker_count(threads), N) std::threads, each drone into its own slot, so the
/// certificate is bit-identical for every thread count.
/// @throws DesignError if an assumption fails or a nominal matrix is not Hurwitz; an exception
///         of a per-drone certification is rethrown, the first by drone index (as the
///         serial loop would).
NetworkCertificate certify_network(const Scenario& scenario, unsigned threads = 0);

/// The same certificate when the earlier stages are known: `graph` = analyze_graph and
/// `design` = design_network of a scenario that differs from this one at most in the w_i,
/// mu_eta and mu_theta, which neither stage reads (a Monte-Carlo sample, a sweep point), so
/// they are not computed again. Bit-identical to certify_network(scenario, threads).
/// @throws DesignError as certify_network.
NetworkCertificate certify_network(const Scenario& scenario, GraphAnalysis graph, NetworkDesign design,
                                   unsigned threads = 0);

/// What certify_network computes from the graph and the design alone, which no w_i, tau_i,
/// mu_eta or mu_theta changes: each drone's nominal part and the exact mu_theta threshold
/// (a function of sigma(L1), the Riccati gain and the target order). The stage value a batch
/// computes once and hands to every sample's certificate.
struct NominalCertificate {
  std::vector<NominalDroneCertificate> drones;  ///< indexed like Scenario::drones
  int target_order{0};                          ///< the target order the threshold is for
  double mu_theta_threshold{0.0};               ///< mu_theta_threshold(sigma(L1), riccati, order)
};

/// The nominal part of the certificate of `scenario` on `graph` and `design` (no check
/// throws here: certify_network with it reports the failures).
NominalCertificate certify_nominal(const Scenario& scenario, const GraphAnalysis& graph, const NetworkDesign& design);

/// certify_network(scenario, graph, design, threads) with `nominal` = certify_nominal of the
/// same graph and design (and a scenario that differs at most in w_i, tau_i, mu_eta,
/// mu_theta): the per-sample work is Abar_ci(w_i, tau_i)'s eigenvalues, the regulator
/// equations, the theta-error abscissa at mu_theta and the consensus terms. Bit-identical to
/// the overload above, verdict and exceptions included.
/// @throws DesignError as certify_network; std::invalid_argument if `nominal` has another
///         drone count, k_i* or target order than `scenario`.
NetworkCertificate certify_network(const Scenario& scenario, GraphAnalysis graph, NetworkDesign design,
                                   const NominalCertificate& nominal, unsigned threads = 0);

}  // namespace formpursuit
