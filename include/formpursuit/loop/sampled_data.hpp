#pragma once
/// @file
/// Sampled data: the HIL discretisation of model.md section 9 with sample period T.
///
/// Every measurement is taken at t = kT. The estimators eta_i, theta_b are forward-Euler
/// discretised; the IMC law is zero-order-hold discretised, z(k+1) = Gc_d z(k) + Gin_d ehat(k),
/// with [[Gc_d, Gin_d], [0, I]] = expm([[Gc, Gin], [0, 0]] T) (no inversion of a possibly
/// singular Gc); u(k) = K z(k) is held over [kT, (k+1)T). Drones, target and formation
/// generators stay continuous.
///
/// Because u is constant between samples, the continuous part (x_i, v0, h_i) is propagated
/// exactly over one period by expm of the continuous block with the held discrete states as
/// augmented constants. The whole sampled loop is then one linear map of the physical state
/// (the robust loop's layout), s(k+1) = Ad s(k): the exact discrete-time closed loop.
///
/// Its stability is decided without the exosystem's and the consensus's neutral modes
/// (eigenvalue 1 and the unit circle). Unlike the continuous loop, the sampled loop is not
/// block triangular in general: the consensus error zeta_i = eta_i - p_i takes the Euler step
/// T v_i(k) while p_i moves continuously, so zeta_i is driven by drone i's motion, and a blind
/// drone's ehat_i reads zeta_i back (a loop drone i -> zeta_i -> drone i, coupled across the
/// graph by L). The radius of the whole loop is therefore computed from Ad itself
/// (delayed_sampled_radius with d = 0) wherever Ad is dense-sized; the block radii (the Euler
/// consensus I - T mu_eta L on the nonzero eigenvalues of L, the Euler theta error
/// I + T (I kron Ups - mu_theta L1 kron F Pi), and per drone the sampled Abar_ci:
///     x(k+1) = Phi_x x(k) + Gamma K z(k),  z(k+1) = Gin_d C x(k) + Gc_d z(k),
/// [[Phi_x, Gamma], [0, I]] = expm([[A_i(k_i* + w_i), B_i], [0, 0]] T))
/// are reported beside it as diagnostics: they are the loop's radius only without that
/// coupling (on swarm-6 at T = 0.01 they give 0.997097 against the loop's 0.997068).

#include <Eigen/Dense>
#include <memory>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/ode/integrate.hpp"

namespace formpursuit {

/// The ZOH-discretised IMC law of one drone.
struct DiscreteController {
  Eigen::MatrixXd Gc_d;   ///< (6 + 3m) square
  Eigen::MatrixXd Gin_d;  ///< (6 + 3m) x 3
};

/// Gc_d, Gin_d read off expm([[Gc, Gin], [0, 0]] T).
DiscreteController discretise_controller(const DroneDesign& design, double T);

/// How sampled_transition evaluates expm(hold T) of the continuous part.
enum class TransitionExponential {
  /// One dense exponential of the whole loop (the bits every sampled run's Ad has had).
  dense,
  /// By the loop's block structure (ode/structured_propagator.hpp: per axis, ~1/3 of the
  /// states, exact zeros elsewhere): exact to rounding, the same matrix to ~1e-13 relative, a
  /// fraction of the cost. For the spectral radius, where the last bits of Ad do not matter.
  structured,
};

/// The exact one-period transition Ad (dense, physical robust layout) of the sampled loop.
/// @throws std::invalid_argument unless T > 0 and the system is the robust loop in physical coordinates.
Eigen::MatrixXd sampled_transition(const Scenario& scenario, const GraphAnalysis& graph, const NetworkDesign& design,
                                   const ClosedLoopSystem& system, double T,
                                   TransitionExponential exponential = TransitionExponential::dense);

/// The spectral radius of a sampled loop's one-sample map M (the physical layout `layout`,
/// followed by d message buffers of 6 N states, loop/unreliable_links.hpp; d = 0: M = Ad)
/// without the neutral modes: the exosystem (v0, h_i), a source block, removed as a principal
/// submatrix; the consensus-neutral eigenvalue 1, whose three eigenvectors (one per axis:
/// every eta_i, every blind theta_i's position entries and every buffered message shifted by
/// one unit) are removed by Wielandt deflation M - V W^T (W^T V = I), which keeps every other
/// eigenvalue. The radius is taken block by block over the strongly connected components of
/// the deflated matrix (numerics/strong_components.hpp; W is chosen to keep them those of M):
/// sigma of a block triangular matrix is the union of its diagonal blocks', so this is the
/// radius of the whole matrix, from eigenvalue problems of a drone's axis (~12 states) on an
/// acyclic graph instead of one of the whole loop.
/// @throws NumericalError if the QR iteration does not converge.
double radius_without_neutral_modes(const Eigen::MatrixXd& M, const StateLayout& layout, long d);

/// Spectral radii of the sampled loop's blocks (exosystem and consensus-zero modes excluded).
struct SampledStability {
  double T{0.0};
  double consensus_radius{0.0};  ///< max |1 - T mu_eta lambda|, lambda != 0 in sigma(L)
  double theta_radius{0.0};      ///< of I + T (I kron Ups - mu_theta L1 kron F Pi); 0 without blind drones
  std::vector<double> drone_radius;  ///< per drone, of the sampled Abar_ci(w_i)
  /// The sampled loop's radius: of Ad itself when `exact`, else the largest block radius.
  double spectral_radius{0.0};
  /// spectral_radius is the whole loop's (dense, at most kExactSampledStates states); false
  /// beyond that size, where it is the largest block radius, which ignores the coupling of
  /// the consensus errors with the drones (see the file comment) and is labelled so.
  bool exact{false};
  bool stable() const { return spectral_radius < 1.0; }
};

/// The largest physical loop whose sampled radius is computed from the dense Ad (the dense
/// sampled transition's limit, SimulationOptions::auto_sampled_exact_states): per evaluation
/// a structured expm, an n x n matrix and the eigenvalue problems of its strongly connected
/// components; largest_stable_period evaluates ~30 periods (analyze --sample-period, CPU: 0.05 s
/// on the paper's 144 states, 0.15 s on 8 generated drones, 288 states, 0.6 s at 720, 1.3 s at
/// 972; the whole-matrix eigenvalue problem of before took 0.4 s, 1.9 s and ~21 s).
inline constexpr Eigen::Index kExactSampledStates = 1000;

/// The shortest sample period whose radii are resolved: below it 1 - T |rate| rounds to 1 for
/// the slow modes, and "stable" could not be told from "neutral".
inline constexpr double kMinSamplePeriod = 1e-9;  // s

/// @throws UsageError unless kMinSamplePeriod <= T is finite.
SampledStability sampled_stability(const Scenario& scenario, const NetworkCertificate& certificate, double T);

/// The same with the loop already assembled (`system`: the robust loop in physical
/// coordinates of `certificate`), for callers that evaluate many periods.
/// @throws UsageError unless kMinSamplePeriod <= T is finite.
SampledStability sampled_stability(const Scenario& scenario, const NetworkCertificate& certificate,
                                   const ClosedLoopSystem& system, double T);

/// The largest T such that every period in (0, T) gives a stable sampled loop, to relative
/// precision 1e-6: doubling from 1e-4 s until the loop is unstable, then bisection on the
/// last bracket (the first crossing of rho = 1 found on that grid).
/// @returns +inf if no instability is found up to 100 s.
double largest_stable_period(const Scenario& scenario, const NetworkCertificate& certificate);

/// The continuous generator of the hold (dense, physical robust layout): A with the rows of
/// every discrete state (eta_i, theta_b, z_i) zeroed, so that expm(Ac tau) s(k) is the state at
/// kT + tau, 0 <= tau <= T: drones, target and formation generators on under the held input,
/// the discrete states constant. sampled_transition's Ad is expm(Ac T) with its discrete rows
/// replaced by the update.
/// @throws std::invalid_argument unless the system is the robust loop in physical coordinates.
Eigen::MatrixXd sampled_hold_generator(const ClosedLoopSystem& system);

/// The sampled loop as an Integrator of the contract: the sample s(k) at t = t0 + kT (t0 =
/// times[0]; an output within 1e-9 T of a sample is that sample, counted from the last output
/// that was one) is Ad applied k times, period by period; an output at t0 + kT + tau between
/// samples is expm(hold tau) s(k) (hold = sampled_hold_generator(), expm cached per distinct
/// tau to 1e-12 T, up to ~256 MB of matrices). Without a hold generator (the two-argument
/// form) output times must be multiples of T. Name "sampled-exact".
/// @throws std::invalid_argument (from integrate()) for a time between samples without a hold generator.
std::unique_ptr<Integrator> make_sampled_integrator(Eigen::MatrixXd Ad, double T);
std::unique_ptr<Integrator> make_sampled_integrator(Eigen::MatrixXd Ad, Eigen::MatrixXd hold, double T);

/// The sampled loop in sparse form (physical robust layout), O(nonzeros of A) to build, no
/// dense n x n object:
///   hold     = A with the rows of every discrete state (eta_i, theta_b, z_i) zeroed: the
///              continuous generator with the held states as augmented constants (sampled_transition's Ac);
///   update   = the discrete rows of Ad: I + T A_rows (forward Euler) for eta / theta, and
///              Gin_d ehat_map_i + Gc_d (ZOH) for z_i;
///   discrete = their state indices, drone by drone (eta_i, theta_i if blind, z_i).
/// @throws std::invalid_argument unless T > 0 and the system is the robust loop in physical coordinates.
SampledLinearSystem sampled_system(const Scenario& scenario, const NetworkDesign& design,
                                   const ClosedLoopSystem& system, double T);

/// The sampled loop integrated by CVODE (make_sampled_cvode_integrator(sampled_system(...))):
/// the drones, target and formation generators continuous under the held input, re-initialised
/// at every sample, the estimators and the IMC law updated by the sparse discrete map.
/// Name "sampled-cvode-bdf" / "sampled-cvode-adams"; outputs at any increasing times (between
/// samples: CVODE's interpolant inside the period, which is never stepped across).
std::unique_ptr<Integrator> make_sampled_cvode_integrator(const Scenario& scenario, const NetworkDesign& design,
                                                          const ClosedLoopSystem& system, double T,
                                                          const CvodeOptions& options = {});

}  // namespace formpursuit
