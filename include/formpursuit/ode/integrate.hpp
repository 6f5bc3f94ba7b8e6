#pragma once
/// @file
/// Integrate: time integration of a constant linear ODE x' = A x (A sparse, CSR) to a list
/// of output times, behind one interface with two back-ends:
///   - CVODE (SUNDIALS 6.4) with BDF or Adams, Newton iterations and KLU on the fixed
///     pattern of M = I - gamma A (our own linear-system function; the symbolic analysis is
///     done once and every later setup is a numeric refactorisation);
///   - the exact propagator x_{k+1} = expm(A h) x_k (dense, scaling and squaring), for
///     verification and for systems of up to a few thousand states.
/// and a sampled-data variant of the CVODE one (make_sampled_cvode_integrator): a held
/// continuous flow between samples and a sparse linear jump of the discrete states at each,
/// CVODE re-initialised at every sample.

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <array>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "formpursuit/core/enum_names.hpp"
#include "formpursuit/numerics/sparse.hpp"

namespace formpursuit {


/// The linear multistep family CVODE uses.
enum class IntegrationMethod {
  bdf,    ///< BDF orders 1-5 (stiffly stable; orders 3-5 are not A-stable near the imaginary axis)
  adams,  ///< Adams-Moulton orders 1-12 (accurate for the oscillatory target/formation modes)
};

inline constexpr std::array<EnumName<IntegrationMethod>, 2> kIntegrationMethodNames{
    {{IntegrationMethod::bdf, "bdf"}, {IntegrationMethod::adams, "adams"}}};
constexpr const auto& enum_table(IntegrationMethod) { return kIntegrationMethodNames; }

/// "bdf" / "adams".
const char* to_string(IntegrationMethod method);

/// The linear solver of CVODE's Newton iterations.
enum class LinearSolverKind {
  klu,    ///< direct: KLU on all of M = I - gamma A (fill-free when the network is acyclic)
  gmres,  ///< SPGMR, preconditioned by KLU on M's block lower triangular part (CvodeOptions::groups)
};

inline constexpr std::array<EnumName<LinearSolverKind>, 2> kLinearSolverNames{
    {{LinearSolverKind::klu, "klu"}, {LinearSolverKind::gmres, "gmres"}}};
constexpr const auto& enum_table(LinearSolverKind) { return kLinearSolverNames; }

/// "klu" / "gmres".
const char* to_string(LinearSolverKind solver);

/// CVODE configuration. Defaults are those of the contract's `simulate`.
struct CvodeOptions {
  IntegrationMethod method{IntegrationMethod::bdf};
  double rtol{1e-10};
  double atol{1e-10};
  long max_steps{200000};   ///< per output interval (CVodeSetMaxNumSteps)
  /// Steps between forced linear-system setups (CVodeSetLSetupFrequency). A is constant,
  /// so M = I - gamma A only changes with gamma, and CVODE already re-forms M when gamma
  /// moved by more than 30 %; forcing it more often would only cost factorisations.
  long lsetup_frequency{1000};
  int max_order{0};         ///< 0: the method's maximum (5 for BDF, 12 for Adams)
  /// false: a CVODE failure ends the integration with IntegrationResult::failure set (and the
  /// statistics so far) instead of throwing; for runs expected to diverge.
  bool throw_on_failure{true};
  /// true: the serial N_Vector's hot loops run in formpursuit's -O3 kernels (Debian's
  /// SUNDIALS is built without optimisation). The kernels reproduce SUNDIALS' arithmetic bit
  /// for bit, so the steps and results are identical either way (docs/performance.md).
  bool fast_vector_ops{true};
  LinearSolverKind linear_solver{LinearSolverKind::klu};
  /// gmres only: the group of every state (e.g. its drone, -1 for shared states). The
  /// preconditioner keeps the couplings into each group from itself, from earlier groups and
  /// from shared states, and drops those from later groups (the cycles' back edges). Empty:
  /// one group, the preconditioner is M itself.
  std::vector<int> groups;
  int gmres_max_krylov{30};  ///< Krylov subspace dimension (SUNLinSol_SPGMR maxl)
  /// GMRES tolerance as a fraction of the Newton tolerance (CVodeSetEpsLin). CVODE's 0.05
  /// let the inexact solves cost steps here (2066 instead of KLU's 1159 on a 1 000-drone
  /// undirected lattice); 0.005 takes KLU's step count with fewer Krylov iterations in all.
  double gmres_eps_lin{0.005};
  /// klu only: KLU's fill-reducing ordering of the diagonal blocks (SUNLinSol_KLUSetOrdering):
  /// 1 = COLAMD (SUNDIALS' default, what every CLI run uses), 0 = AMD. KLU's analysis
  /// workspace is about 2.2 nnz + 10 n integers for COLAMD against nnz + 1 for AMD (59 MB
  /// against 14 MB at N = 10 000, the transient peak of a large run: docs/performance.md
  /// section 15). Other pivots, so the trajectory differs in the last bits.
  /// @throws std::invalid_argument (at integration) unless 0 or 1.
  int klu_ordering{1};
};

/// Counters of one integration (CVODE's, or the exact propagator's few).
struct IntegratorStatistics {
  long steps{0};                 ///< internal steps (exact propagator: output steps)
  long rhs_evals{0};             ///< f = A x evaluations
  long linear_setups{0};         ///< M = I - gamma A formed and refactorised (KLU)
  long linsys_evals{0};          ///< calls of our linear-system function
  long nonlinear_iterations{0};  ///< Newton iterations
  long nonlinear_failures{0};    ///< Newton convergence failures
  long error_test_failures{0};
  long expm_evaluations{0};      ///< exact propagator: distinct expm(A h) computed
  long restarts{0};              ///< sampled CVODE: re-initialisations (one per sample period)
  long linear_iterations{0};     ///< gmres: Krylov iterations (CVodeGetNumLinIters)
  long linear_failures{0};       ///< gmres: linear convergence failures (CVodeGetNumLinConvFails)
  int last_order{0};
  double last_step{0.0};
};

/// Called at every output time with its index k, the time and the state there.
/// Return false to stop the integration early (e.g. on interrupt or divergence).
using Observer = std::function<bool(std::size_t k, double t, const Eigen::Ref<const Eigen::VectorXd>& x)>;

struct IntegrationResult {
  IntegratorStatistics stats;
  std::size_t outputs{0};  ///< number of output times delivered to the observer
  bool stopped_early{false};
  std::string failure;     ///< the integrator's error (only with throw_on_failure = false)
};

/// One integrator of x' = A x. The matrix is fixed at construction.
class Integrator {
 public:
  virtual ~Integrator() = default;
  /// Integrates from times[0] (where x = x0) through times (strictly increasing), calling
  /// `observer` at each, times[0] included.
  /// @throws std::invalid_argument for a size mismatch or non-increasing times.
  /// @throws NumericalError if the integrator fails (CVODE's function and flag named),
  ///         unless CvodeOptions::throw_on_failure is false.
  virtual IntegrationResult integrate(const Eigen::Ref<const Eigen::VectorXd>& x0,
                                      const std::vector<double>& times, const Observer& observer) = 0;
  /// "cvode-bdf", "cvode-adams", "expm", "sampled-cvode-bdf", "sampled-cvode-adams" or "sampled-exact".
  virtual std::string name() const = 0;
};

/// CVODE with Newton + KLU. `A` is copied (its pattern plus an explicit diagonal).
/// @throws std::invalid_argument unless A is square.
std::unique_ptr<Integrator> make_cvode_integrator(const SparseMatrixCSR& A, const CvodeOptions& options = {});

/// One saturating input of a linear loop (model.md section 12): the commanded value
/// u = g . x, the applied value sat(u) = max(-limit, min(limit, u)); the difference
/// sat(u) - u enters the derivative through the column b:
///     x' = A x + sum_c b_c (sat(g_c . x) - g_c . x).
/// Sparse (index, value) lists; limit > 0 (finite).
struct SaturationChannel {
  std::vector<std::pair<Eigen::Index, double>> gain;   ///< g
  std::vector<std::pair<Eigen::Index, double>> input;  ///< b
  double limit{0.0};
};

/// A linear loop with saturating inputs: piecewise affine, x' = A_S x + c_S on each set S of
/// saturated channels (A_S = A - sum_{c in S} b_c g_c^T, c_S = sum_{c in S} b_c s_c limit_c
/// with s_c = +-1 the side). The field is continuous across a kink |g_c . x| = limit_c.
struct SaturatedLinearSystem {
  SparseMatrixCSR A;
  std::vector<SaturationChannel> channels;
  /// Called at every kink CVODE's root finding locates: (t, channel, new side -1 / 0 / +1).
  std::function<void(double, std::size_t, int)> on_kink;
};

/// CVODE (BDF or Adams, Newton + KLU on the pattern of I - gamma A_S) for a saturated loop:
/// two root functions per channel, g_c . x -+ limit_c (CVodeRootInit); on a root the active
/// set changes and CVODE is re-initialised there (CVodeReInit), so no step crosses a kink
/// and every piece is integrated as the linear system it is. Output times are reached in
/// CV_NORMAL mode (interpolated inside a piece). `restarts` counts the kinks. KLU only.
/// Name "cvode-bdf-saturated" / "cvode-adams-saturated".
/// @throws std::invalid_argument unless A is square, every index is in range and every limit
///         is positive and finite, or for the gmres linear solver.
std::unique_ptr<Integrator> make_saturated_cvode_integrator(SaturatedLinearSystem system, const CvodeOptions& options = {});

/// A linear sampled-data loop with n states, r of them discrete (held between samples):
///   between samples        x' = H x           (H = `hold`: the rows of the discrete states are
///                                               zero, so they stay at their sampled values);
///   at every sample t_k    x_d(t_k + T) = D x(t_k)  (D = `update`, r x n; its row j is the new
///                                               value of state discrete[j]);
/// i.e. over one period: d = D x(t_k), x <- flow of H over T, then x_d <- d.
struct SampledLinearSystem {
  SparseMatrixCSR hold;                 ///< H, n x n
  SparseMatrixCSR update;               ///< D, r x n
  std::vector<Eigen::Index> discrete;   ///< the r discrete states, in D's row order
  double period{0.0};                   ///< T > 0
  /// Clipped held inputs (model.md section 12): each channel's gain reads discrete states
  /// only, so u = g . x is constant over a period; the period's flow then gets the constant
  /// forcing b (sat(u) - u) of the sample. An entry of b at a discrete state j is a jump of the
  /// update instead, x_j(t_k + T) = (D x(t_k))_j + b_j (sat(u) - u) (the sampled anti-windup
  /// term, loop/sampled_saturation.hpp). Empty: no limit (the flow is x' = H x exactly).
  std::vector<SaturationChannel> saturation;
};

/// CVODE (BDF or Adams, Newton + KLU on the pattern of I - gamma H) for a sampled loop:
/// the SUNDIALS objects and the pattern are built once per integrate() call; each period
/// re-initialises CVODE at the sample (CVodeReInit: the held input jumps there, so no
/// multistep history may cross it) with the stop time at the next sample, so every sample is
/// reached exactly (CVODE never steps across one). Output times are any increasing times
/// from times[0] (a sampling instant); one within 1e-9 of a period of a sample is that sample
/// (the row is the state reached there, the discrete update applied), one between
/// samples is CVODE's interpolant inside the period (the held flow, discrete states constant),
/// the period then integrated on to its sample as if no output had been asked. Statistics are summed over the periods (last_order/last_step: the last
/// period's); `restarts` counts the periods. Name "sampled-cvode-bdf" / "sampled-cvode-adams".
/// @throws std::invalid_argument unless T > 0, H is square, D is r x n, the discrete indices
///         are distinct and in range and H's discrete rows are empty.
std::unique_ptr<Integrator> make_sampled_cvode_integrator(SampledLinearSystem system, const CvodeOptions& options = {});

/// Where t lies among the sampling instants anchor + j T: `samples` whole periods from anchor
/// to the last sample at or before t, and tau = t - (anchor + samples T) in (0, T), or 0 when
/// t is a sample (the ratio (t - anchor) / T within 1e-9 of an integer, relatively).
struct SamplePosition {
  long samples{0};
  double tau{0.0};
};
SamplePosition sample_position(double t, double anchor, double T);

/// The exact propagator: E = expm(A h) by scaling and squaring (Eigen's MatrixFunctions,
/// Pade 13), computed once per distinct output step h and applied densely, x_{k+1} = E x_k.
/// Memory O(n^2), setup O(n^3): meant for n up to a few thousand.
/// @throws std::invalid_argument unless A is square.
std::unique_ptr<Integrator> make_exact_integrator(const SparseMatrixCSR& A);

/// Output times 0, dt, 2 dt, ..., computed as k * dt (no accumulated drift), through t_end;
/// when t_end is not a multiple of dt (to 1e-9 dt) t_end itself is appended.
/// @throws std::invalid_argument unless dt > 0 and t_end >= 0 are finite and t_end / dt is at
///         most kMaxOutputSteps (scenario.hpp).
std::vector<double> output_times(double t_end, double dt);

}  // namespace formpursuit
