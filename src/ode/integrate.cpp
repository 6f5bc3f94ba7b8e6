#include "formpursuit/ode/integrate.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/core/limits.hpp"
#include "ode/block_preconditioner.hpp"
#include "ode/shifted_pattern.hpp"
#include "ode/sundials_wrappers.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::VectorXd;

void check_square(const SparseMatrixCSR& A, const char* who) {
  if (A.rows() != A.cols()) throw std::invalid_argument(std::string(who) + ": A must be square");
}

void check_times(const Eigen::Ref<const VectorXd>& x0, Index n, const std::vector<double>& times) {
  if (x0.size() != n)
    throw std::invalid_argument("integrate: x0 has " + std::to_string(x0.size()) + " entries, A is " +
                                std::to_string(n) + " square");
  if (times.empty()) throw std::invalid_argument("integrate: no output times");
  for (std::size_t k = 1; k < times.size(); ++k)
    if (!(times[k] > times[k - 1])) throw std::invalid_argument("integrate: output times must increase strictly");
}

// ---------------------------------------------------------------------------------------
// CVODE

/// x' = A x as CVODE sees it: A in CSR, the pattern of M = I - gamma A (A's pattern plus the
/// whole diagonal, explicit even where A's diagonal is zero: KLU pivots on it; sorted column
/// indices within each row), and the callbacks, whose user data is this object.
class LinearOde {
 public:
  /// Keeps no copy of A: the pattern of M holds A's values and serves the right-hand side
  /// too (ShiftedPattern::a_product, bit for bit Eigen's A * x). With options.linear_solver
  /// == gmres the block preconditioner, which reads A itself, is built here.
  LinearOde(const SparseMatrixCSR& A, const char* who, const CvodeOptions& options)
      : n_(checked_square(A, who)), pattern_(A, keep_all) {
    if (options.linear_solver == LinearSolverKind::gmres)
      preconditioner_ = std::make_unique<detail::BlockPreconditioner>(A, options.groups);
  }

  Index dim() const { return n_; }

  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data);
  static int linsys(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix M, sunbooleantype jok,
                    sunbooleantype* jcur, sunrealtype gamma, void* user_data, N_Vector, N_Vector, N_Vector);
  static void error_handler(int code, const char* module, const char* function, char* msg, void* user_data);
  // GMRES: J v = A v, and the block preconditioner's setup and solve.
  static int jtimes(N_Vector v, N_Vector Jv, sunrealtype t, N_Vector y, N_Vector fy, void* user_data, N_Vector tmp);
  static int psetup(sunrealtype t, N_Vector y, N_Vector fy, sunbooleantype jok, sunbooleantype* jcur,
                    sunrealtype gamma, void* user_data);
  static int psolve(sunrealtype t, N_Vector y, N_Vector fy, N_Vector r, N_Vector z, sunrealtype gamma,
                    sunrealtype delta, int lr, void* user_data);

  /// The GMRES preconditioner must have been built (options.linear_solver == gmres at construction).
  void require_preconditioner() const {
    if (!preconditioner_) throw std::logic_error("LinearOde: gmres session on a LinearOde built for klu");
  }

  /// Writes the pattern of M into a CSR SUNMatrix of nonzeros() entries.
  void write_pattern(SUNMatrix M) const {
    std::copy(pattern_.row_ptr.begin(), pattern_.row_ptr.end(), SUNSparseMatrix_IndexPointers(M));
    std::copy(pattern_.col_idx.begin(), pattern_.col_idx.end(), SUNSparseMatrix_IndexValues(M));
  }
  sunindextype nonzeros() const { return static_cast<sunindextype>(pattern_.nonzeros()); }

  long linsys_calls{0};
  std::string last_error;
  /// A constant term added to A x (the sampled loop's clipped held inputs); empty: none, and
  /// the right-hand side is A x exactly.
  VectorXd forcing;

 private:
  static bool keep_all(Index, Index) { return true; }
  static Index checked_square(const SparseMatrixCSR& A, const char* who) {
    check_square(A, who);
    if (A.nonZeros() + A.rows() > std::numeric_limits<int>::max())
      throw std::invalid_argument(std::string(who) + ": more than 2^31 - 1 nonzeros in I - gamma A");
    return A.rows();
  }

  Index n_;
  std::unique_ptr<detail::BlockPreconditioner> preconditioner_;
  /// M = I - gamma A on A's pattern + the diagonal. 32-bit indices (widened to sunindextype
  /// when copied into the SUNMatrix): 4 bytes per entry less than sunindextype's 8, 0.7 kB
  /// per drone (checked_square bounds nnz + n).
  detail::ShiftedPattern<int> pattern_;
};

int LinearOde::rhs(sunrealtype, N_Vector y, N_Vector ydot, void* user_data) {
  const auto* self = static_cast<const LinearOde*>(user_data);
  self->pattern_.a_product(N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));  // one pass over the nonzeros
  if (self->forcing.size() > 0) {
    Eigen::Map<VectorXd> f(N_VGetArrayPointer(ydot), self->n_);
    f += self->forcing;
  }
  return 0;
}

int LinearOde::linsys(sunrealtype, N_Vector, N_Vector, SUNMatrix M, sunbooleantype, sunbooleantype* jcur,
                      sunrealtype gamma, void* user_data, N_Vector, N_Vector, N_Vector) {
  auto* self = static_cast<LinearOde*>(user_data);
  ++self->linsys_calls;
  // The whole pattern is rewritten every time: SUNDIALS 6.4's SUNMatZero_Sparse (which other
  // code paths may call) clears the index arrays too. Copying nnz + n + 1 integers is cheap
  // next to the refactorisation that follows.
  self->write_pattern(M);
  self->pattern_.shifted_values(gamma, SUNSparseMatrix_Data(M));
  // The Jacobian is A, exact and constant: it is always current, so on a Newton failure
  // CVODE should shrink the step rather than ask for a "fresh" Jacobian.
  *jcur = SUNTRUE;
  return 0;
}

int LinearOde::jtimes(N_Vector v, N_Vector Jv, sunrealtype, N_Vector, N_Vector, void* user_data, N_Vector) {
  const auto* self = static_cast<const LinearOde*>(user_data);
  self->pattern_.a_product(N_VGetArrayPointer(v), N_VGetArrayPointer(Jv));  // the Jacobian of x' = A x (+ forcing) is A
  return 0;
}

// Callback errors are recorded and reported as unrecoverable (-1): an exception must not
// cross SUNDIALS' C frames.
int LinearOde::psetup(sunrealtype, N_Vector, N_Vector, sunbooleantype, sunbooleantype* jcur, sunrealtype gamma,
                      void* user_data) {
  auto* self = static_cast<LinearOde*>(user_data);
  ++self->linsys_calls;
  *jcur = SUNTRUE;  // A is exact and constant (see linsys)
  try {
    self->preconditioner_->setup(gamma);
    return 0;
  } catch (const std::exception& e) {
    self->last_error = e.what();
    return -1;
  }
}

int LinearOde::psolve(sunrealtype, N_Vector, N_Vector, N_Vector r, N_Vector z, sunrealtype, sunrealtype, int,
                      void* user_data) {
  auto* self = static_cast<LinearOde*>(user_data);
  try {
    self->preconditioner_->solve(N_VGetArrayPointer(r), N_VGetArrayPointer(z));
    return 0;
  } catch (const std::exception& e) {
    self->last_error = e.what();
    return -1;
  }
}

void LinearOde::error_handler(int code, const char*, const char* function, char* msg, void* user_data) {
  if (code >= 0) return;  // warnings (e.g. t + h == t) are not failures; the flags say what matters
  auto* self = static_cast<LinearOde*>(user_data);
  self->last_error = std::string(function) + ": " + msg;
}

/// The SUNDIALS objects of one CVODE integration of a LinearOde (declaration order = creation
/// order; destruction runs in reverse, cvode memory first).
class CvodeSession {
 public:
  /// CVodeInit at (t0, x0) with the options, KLU and our linear-system function attached.
  CvodeSession(LinearOde& ode, const CvodeOptions& options, double t0, const Eigen::Ref<const VectorXd>& x0)
      : ode_(ode), options_(options) {
    using namespace sundials;
    const Index n = ode_.dim();
    y_ = make_serial_vector(n, ctx_);
    if (options_.fast_vector_ops) install_fast_vector_ops(y_.get());  // before CVodeInit clones y
    state() = x0;
    const bool gmres = options_.linear_solver == LinearSolverKind::gmres;
    if (gmres) {
      ode_.require_preconditioner();
      LS_ = make_spgmr(y_.get(), options_.gmres_max_krylov, ctx_);
    } else {
      M_ = make_csr_matrix(n, ode_.nonzeros(), ctx_);
      ode_.write_pattern(M_.get());
      LS_ = make_klu(y_.get(), M_.get(), ctx_);
      if (options_.klu_ordering != 0 && options_.klu_ordering != 1)
        throw std::invalid_argument("CvodeOptions::klu_ordering must be 0 (AMD) or 1 (COLAMD)");
      if (options_.klu_ordering != 1)  // 1 is SUNLinSol_KLU's own default: left untouched
        sundials::check_cvls(SUNLinSol_KLUSetOrdering(LS_.get(), options_.klu_ordering), "SUNLinSol_KLUSetOrdering");
    }
    mem_ = make_cvode(options_.method == IntegrationMethod::bdf ? CV_BDF : CV_ADAMS, ctx_);
    void* cv = mem_.get();
    std::string& err = ode_.last_error;
    check_cvode(CVodeSetErrHandlerFn(cv, &LinearOde::error_handler, &ode_), "CVodeSetErrHandlerFn");
    check_cvode(CVodeInit(cv, &LinearOde::rhs, t0, y_.get()), "CVodeInit", err);
    check_cvode(CVodeSStolerances(cv, options_.rtol, options_.atol), "CVodeSStolerances", err);
    check_cvode(CVodeSetUserData(cv, &ode_), "CVodeSetUserData");
    check_cvode(CVodeSetMaxNumSteps(cv, options_.max_steps), "CVodeSetMaxNumSteps", err);
    if (options_.max_order > 0) check_cvode(CVodeSetMaxOrd(cv, options_.max_order), "CVodeSetMaxOrd", err);
    check_cvls(CVodeSetLinearSolver(cv, LS_.get(), M_.get()), "CVodeSetLinearSolver");
    if (gmres) {
      check_cvls(CVodeSetJacTimes(cv, nullptr, &LinearOde::jtimes), "CVodeSetJacTimes");
      check_cvls(CVodeSetPreconditioner(cv, &LinearOde::psetup, &LinearOde::psolve), "CVodeSetPreconditioner");
      check_cvls(CVodeSetEpsLin(cv, options_.gmres_eps_lin), "CVodeSetEpsLin");
    } else {
      check_cvls(CVodeSetLinSysFn(cv, &LinearOde::linsys), "CVodeSetLinSysFn");
    }
    // With our own linear-system (or preconditioner) function "Jacobian evaluation" only
    // means "jok = false"; A never changes, so never ask for one on a schedule.
    check_cvls(CVodeSetJacEvalFrequency(cv, std::numeric_limits<long>::max() / 2), "CVodeSetJacEvalFrequency");
    check_cvode(CVodeSetLSetupFrequency(cv, options_.lsetup_frequency), "CVodeSetLSetupFrequency", err);
  }

  void* cvode() const { return mem_.get(); }
  N_Vector y() const { return y_.get(); }
  Eigen::Map<VectorXd> state() { return Eigen::Map<VectorXd>(N_VGetArrayPointer(y_.get()), ode_.dim()); }

  /// Never step past t (a diverging system would otherwise be integrated further than asked;
  /// the sampled loop must not cross a sample).
  void set_stop_time(double t) {
    sundials::check_cvode(CVodeSetStopTime(mem_.get(), t), "CVodeSetStopTime", ode_.last_error);
  }

  /// CVodeReInit at t0 from the current state() (the history is discarded).
  void restart(double t0) {
    sundials::check_cvode(CVodeReInit(mem_.get(), t0, y_.get()), "CVodeReInit", ode_.last_error);
  }

  /// CVODE's counters since the last (re)initialisation (linsys_evals not included).
  IntegratorStatistics counters() const {
    using sundials::check_cvode;
    void* mem = mem_.get();
    IntegratorStatistics s;
    check_cvode(CVodeGetNumSteps(mem, &s.steps), "CVodeGetNumSteps");
    check_cvode(CVodeGetNumRhsEvals(mem, &s.rhs_evals), "CVodeGetNumRhsEvals");
    check_cvode(CVodeGetNumLinSolvSetups(mem, &s.linear_setups), "CVodeGetNumLinSolvSetups");
    check_cvode(CVodeGetNumErrTestFails(mem, &s.error_test_failures), "CVodeGetNumErrTestFails");
    check_cvode(CVodeGetNumNonlinSolvIters(mem, &s.nonlinear_iterations), "CVodeGetNumNonlinSolvIters");
    check_cvode(CVodeGetNumNonlinSolvConvFails(mem, &s.nonlinear_failures), "CVodeGetNumNonlinSolvConvFails");
    check_cvode(CVodeGetLastOrder(mem, &s.last_order), "CVodeGetLastOrder");
    check_cvode(CVodeGetLastStep(mem, &s.last_step), "CVodeGetLastStep");
    if (options_.linear_solver == LinearSolverKind::gmres) {
      sundials::check_cvls(CVodeGetNumLinIters(mem, &s.linear_iterations), "CVodeGetNumLinIters");
      sundials::check_cvls(CVodeGetNumLinConvFails(mem, &s.linear_failures), "CVodeGetNumLinConvFails");
    }
    return s;
  }

 private:
  LinearOde& ode_;
  CvodeOptions options_;
  sundials::Context ctx_;
  sundials::Vector y_;
  sundials::Matrix M_;
  sundials::LinearSolver LS_;
  sundials::CvodeMemory mem_;
};

/// total += the counters of one period (`after` - `before`, both since the same (re)init).
void accumulate(IntegratorStatistics& total, const IntegratorStatistics& before, const IntegratorStatistics& after) {
  total.steps += after.steps - before.steps;
  total.rhs_evals += after.rhs_evals - before.rhs_evals;
  total.linear_setups += after.linear_setups - before.linear_setups;
  total.error_test_failures += after.error_test_failures - before.error_test_failures;
  total.nonlinear_iterations += after.nonlinear_iterations - before.nonlinear_iterations;
  total.nonlinear_failures += after.nonlinear_failures - before.nonlinear_failures;
  total.linear_iterations += after.linear_iterations - before.linear_iterations;
  total.linear_failures += after.linear_failures - before.linear_failures;
  total.last_order = after.last_order;
  total.last_step = after.last_step;
}

std::string failure_detail(double target, double reached, const std::string& last_error) {
  std::string detail = "integrating to t = " + format_exact(target) + " (reached " + format_exact(reached) + ")";
  if (!last_error.empty()) detail += "; " + last_error;
  return detail;
}

class CvodeIntegrator final : public Integrator {
 public:
  CvodeIntegrator(const SparseMatrixCSR& A, const CvodeOptions& options)
      : ode_(A, "make_cvode_integrator", options), options_(options) {}

  std::string name() const override {
    return std::string(options_.method == IntegrationMethod::bdf ? "cvode-bdf" : "cvode-adams") +
           (options_.linear_solver == LinearSolverKind::gmres ? "-gmres" : "");
  }

  IntegrationResult integrate(const Eigen::Ref<const VectorXd>& x0, const std::vector<double>& times,
                              const Observer& observer) override;

 private:
  LinearOde ode_;
  CvodeOptions options_;
};

IntegrationResult CvodeIntegrator::integrate(const Eigen::Ref<const VectorXd>& x0, const std::vector<double>& times,
                                             const Observer& observer) {
  check_times(x0, ode_.dim(), times);
  ode_.linsys_calls = 0;
  ode_.last_error.clear();

  IntegrationResult result;
  CvodeSession session(ode_, options_, times.front(), x0);
  session.set_stop_time(times.back());
  auto ymap = session.state();
  auto statistics = [&] {
    result.stats = session.counters();
    result.stats.linsys_evals = ode_.linsys_calls;
  };

  if (!observer(0, times.front(), ymap)) {
    result.stopped_early = true;
    result.outputs = 1;
    statistics();
    return result;
  }
  result.outputs = 1;
  for (std::size_t k = 1; k < times.size(); ++k) {
    sunrealtype tret = times[k - 1];
    const int flag = CVode(session.cvode(), times[k], session.y(), &tret, CV_NORMAL);
    if (flag < 0) {
      const std::string detail = failure_detail(times[k], tret, ode_.last_error);
      if (options_.throw_on_failure) sundials::check_cvode(flag, "CVode", detail);
      result.failure = "CVode failed: " + sundials::cvode_flag_name(flag) + ": " + detail;
      result.stopped_early = true;
      break;
    }
    ++result.outputs;
    // CV_NORMAL interpolates to times[k] exactly; report the requested time, not tret, so
    // the grid stays k * dt bit for bit.
    if (!observer(k, times[k], ymap)) {
      result.stopped_early = true;
      break;
    }
  }
  statistics();
  return result;
}

// ---------------------------------------------------------------------------------------
// Sampled-data CVODE: held flow between samples, sparse jump at each

class SampledCvodeIntegrator final : public Integrator {
 public:
  SampledCvodeIntegrator(SampledLinearSystem system, const CvodeOptions& options)
      : ode_(system.hold, "make_sampled_cvode_integrator", options),
        D_(std::move(system.update)),
        discrete_(std::move(system.discrete)),
        T_(system.period),
        saturation_(std::move(system.saturation)),
        options_(options) {
    const Index n = ode_.dim();
    if (!(std::isfinite(T_) && T_ > 0.0))
      throw std::invalid_argument("make_sampled_cvode_integrator: the period must be positive");
    if (D_.cols() != n || D_.rows() != static_cast<Index>(discrete_.size()))
      throw std::invalid_argument("make_sampled_cvode_integrator: the update map must be (discrete states) x n");
    std::vector<char> seen(static_cast<std::size_t>(n), 0);
    SparseMatrixCSR H = system.hold;
    H.makeCompressed();
    for (Index j : discrete_) {
      if (j < 0 || j >= n || seen[static_cast<std::size_t>(j)])
        throw std::invalid_argument("make_sampled_cvode_integrator: discrete state indices must be distinct and in range");
      seen[static_cast<std::size_t>(j)] = 1;
      for (SparseMatrixCSR::InnerIterator it(H, j); it; ++it)
        if (it.value() != 0.0)
          throw std::invalid_argument("make_sampled_cvode_integrator: the hold generator must not move discrete state " +
                                      std::to_string(j));
    }
    D_.makeCompressed();
    discrete_row_.assign(static_cast<std::size_t>(n), -1);
    for (std::size_t i = 0; i < discrete_.size(); ++i) discrete_row_[static_cast<std::size_t>(discrete_[i])] = static_cast<Index>(i);
    for (const SaturationChannel& c : saturation_) {
      if (!(std::isfinite(c.limit) && c.limit > 0.0))
        throw std::invalid_argument("make_sampled_cvode_integrator: a saturation limit must be positive and finite");
      for (const auto& [j, g] : c.gain)
        if (j < 0 || j >= n || !seen[static_cast<std::size_t>(j)] || !std::isfinite(g))
          throw std::invalid_argument("make_sampled_cvode_integrator: a saturated input must read discrete states only");
      for (const auto& [j, b] : c.input)
        if (j < 0 || j >= n || !std::isfinite(b))
          throw std::invalid_argument("make_sampled_cvode_integrator: a saturation input index is out of range");
    }
  }

  std::string name() const override {
    return std::string(options_.method == IntegrationMethod::bdf ? "sampled-cvode-bdf" : "sampled-cvode-adams") +
           (options_.linear_solver == LinearSolverKind::gmres ? "-gmres" : "");
  }

  IntegrationResult integrate(const Eigen::Ref<const VectorXd>& x0, const std::vector<double>& times,
                              const Observer& observer) override;

 private:
  LinearOde ode_;
  SparseMatrixCSR D_;
  std::vector<Index> discrete_;
  double T_;
  std::vector<SaturationChannel> saturation_;
  CvodeOptions options_;
  std::vector<Index> discrete_row_;  ///< per state, its row in D (-1: continuous)

 public:
  /// The clipped held inputs of the period that starts at the sampled state x, u_c = g_c . x:
  /// the flow's forcing (LinearOde::forcing) sum_c b_c (sat(u_c) - u_c) over the continuous
  /// entries of b_c, and the update's jump over its discrete entries (added to d, the discrete
  /// update D x: the sampled anti-windup term); both left empty when none clips.
  void set_forcing(const Eigen::Ref<const VectorXd>& x, VectorXd& d) {
    ode_.forcing.resize(0);
    for (const SaturationChannel& c : saturation_) {
      double u = 0.0;
      for (const auto& [j, g] : c.gain) u += g * x(j);
      const double clipped = std::max(-c.limit, std::min(c.limit, u));
      if (clipped == u) continue;
      for (const auto& [j, b] : c.input) {
        const Index row = discrete_row_[static_cast<std::size_t>(j)];
        if (row >= 0) {
          d(row) += b * (clipped - u);
          continue;
        }
        if (ode_.forcing.size() == 0) ode_.forcing = VectorXd::Zero(ode_.dim());
        ode_.forcing(j) += b * (clipped - u);
      }
    }
  }
};

IntegrationResult SampledCvodeIntegrator::integrate(const Eigen::Ref<const VectorXd>& x0,
                                                    const std::vector<double>& times, const Observer& observer) {
  check_times(x0, ode_.dim(), times);
  // The periods [ta, tb] between consecutive samples, run-length coded: a run is the periods
  // j .. j + count - 1 after `anchor`, ta = anchor + j T, the last one ending at tb and
  // holding the run's outputs (inside it, and at its end). Samples are counted from the last
  // output time that was one (the anchor) and an output at a sample is its period's tb, as
  // when every output had to be a sample: those runs integrate exactly as before.
  struct Run {
    double anchor{0.0};
    long j{0}, count{0};
    double tb{0.0};
    std::size_t first{0}, inside{0};  ///< outputs first .. first + inside - 1 lie inside the last period
    std::size_t at_end{0};            ///< the output at tb, or 0 for none
  };
  std::vector<Run> plan;
  {
    double anchor = times.front();
    long done = 0;      // samples passed since the anchor: the current period starts at sample(done)
    bool open = false;  // plan.back() is that current period (opened by an output inside it)
    auto sample = [&](long j) { return anchor + static_cast<double>(j) * T_; };
    for (std::size_t k = 1; k < times.size(); ++k) {
      const SamplePosition p = sample_position(times[k], anchor, T_);
      if (p.tau == 0.0 && p.samples <= 0) throw std::invalid_argument("sampled integrator: output times must be increasing");
      if (p.samples > done) {
        const bool at_sample = p.tau == 0.0;
        long start = done;
        if (open) {  // the open period ends at sample(done + 1)
          if (at_sample && p.samples == done + 1) {
            plan.back().tb = times[k];
            plan.back().at_end = k;
          }
          start = done + 1;
          open = false;
        }
        if (start < p.samples)
          plan.push_back(Run{anchor, start, p.samples - start, at_sample ? times[k] : sample(p.samples), 0, 0, at_sample ? k : 0});
        done = p.samples;
      }
      if (p.tau == 0.0) {
        anchor = times[k];
        done = 0;
      } else {
        if (!open) plan.push_back(Run{anchor, done, 1, sample(done + 1), k, 0, 0});
        open = true;
        ++plan.back().inside;
      }
    }
  }
  ode_.linsys_calls = 0;
  ode_.last_error.clear();
  ode_.forcing.resize(0);

  IntegrationResult result;
  // One session for the whole run (context, vectors, matrix, KLU, CVODE memory, pattern): only
  // CVodeReInit per period. KLU's symbolic analysis may be redone after a re-init (CVODE
  // re-initialises its linear solver); a variant that kept it measured no gain at 144 or 5388
  // states, next to the ~12 numeric refactorisations per period as the step grows again.
  CvodeSession session(ode_, options_, times.front(), x0);
  auto y = session.state();
  VectorXd d(D_.rows()), at_tb(ode_.dim());
  auto finish = [&] {
    result.stats.linsys_evals = ode_.linsys_calls;
    return result;
  };
  auto fail = [&](int flag, double tb, double tret, const IntegratorStatistics& before) {
    const std::string detail = failure_detail(tb, tret, ode_.last_error);
    if (options_.throw_on_failure) sundials::check_cvode(flag, "CVode", detail);
    result.failure = "CVode failed: " + sundials::cvode_flag_name(flag) + ": " + detail;
    result.stopped_early = true;
    accumulate(result.stats, before, session.counters());
    return finish();
  };

  result.outputs = 1;
  if (!observer(0, times.front(), y)) {
    result.stopped_early = true;
    return finish();
  }
  for (std::size_t q = 0; q < plan.size(); ++q) {
    const Run& R = plan[q];
    for (long r = 0; r < R.count; ++r) {
      const bool last = r + 1 == R.count;
      const long j = R.j + r;
      // Sample times anchor + j T (no drift), the run's last end exact.
      const double ta = R.anchor + static_cast<double>(j) * T_;
      const double tb = last ? R.tb : R.anchor + static_cast<double>(j + 1) * T_;
      const std::size_t inside = last ? R.inside : 0, at_end = last ? R.at_end : 0;
      const bool tail = last && q + 1 == plan.size() && at_end == 0;  // the run ends inside this period
      d.noalias() = D_ * y;  // the discrete update from the sampled state s(t_a)
      if (!saturation_.empty()) set_forcing(y, d);  // the held u(k) = K z(k), clipped
      session.restart(ta);   // the held input jumped at t_a: no multistep history across it
      session.set_stop_time(tb);
      const IntegratorStatistics before = session.counters();
      sunrealtype tret = ta;
      if (inside == 0) {
        const int flag = CVode(session.cvode(), tb, session.y(), &tret, CV_NORMAL);
        if (flag < 0) return fail(flag, tb, tret, before);
      } else {
        // One step at a time towards tb (the same steps as one CV_NORMAL call to tb: the
        // first step is sized from tout = tb either way, the stop time cuts the last), the
        // outputs inside read off CVODE's interpolant; the TSTOP return leaves y at tb.
        std::size_t next = 0;
        for (;;) {
          const int flag = CVode(session.cvode(), tb, session.y(), &tret, CV_ONE_STEP);
          if (flag < 0) return fail(flag, tb, tret, before);
          const bool reached = flag == CV_TSTOP_RETURN || tret >= tb;
          // The step that reaches tb may pass outputs too: keep the state at tb they overwrite.
          const bool restore = reached && next < inside;
          if (restore) at_tb = y;
          for (; next < inside && (reached || tret >= times[R.first + next]); ++next) {
            // y is only CVODE's output vector: the interpolant at t overwrites it, the
            // stepping goes on from CVODE's own history.
            const std::size_t k = R.first + next;
            const int dky = CVodeGetDky(session.cvode(), std::min(times[k], static_cast<double>(tret)), 0, session.y());
            if (dky < 0) sundials::check_cvode(dky, "CVodeGetDky", ode_.last_error);
            ++result.outputs;
            if (!observer(k, times[k], y)) {
              result.stopped_early = true;
              accumulate(result.stats, before, session.counters());
              return finish();
            }
          }
          if (restore) y = at_tb;
          if (tail && next == inside) break;
          if (reached) break;
        }
      }
      accumulate(result.stats, before, session.counters());
      ++result.stats.restarts;
      if (tail) return finish();
      for (std::size_t i = 0; i < discrete_.size(); ++i) y(discrete_[i]) = d(static_cast<Index>(i));
      if (at_end != 0) {
        ++result.outputs;
        if (!observer(at_end, times[at_end], y)) {
          result.stopped_early = true;
          return finish();
        }
      }
    }
  }
  return finish();
}

// ---------------------------------------------------------------------------------------
// Exact propagator

class ExactIntegrator final : public Integrator {
 public:
  explicit ExactIntegrator(const SparseMatrixCSR& A) : A_(Eigen::MatrixXd(A)) { check_square(A, "make_exact_integrator"); }

  std::string name() const override { return "expm"; }

  IntegrationResult integrate(const Eigen::Ref<const VectorXd>& x0, const std::vector<double>& times,
                              const Observer& observer) override {
    check_times(x0, A_.rows(), times);
    IntegrationResult result;
    cache_.clear();
    // k * dt - (k - 1) * dt differs from dt by rounding of t (a few ulp of t_end); those
    // steps are all "dt" and share one exponential, which then advances exactly k * dt.
    const double same_step = 1e-12 * std::max(1.0, std::abs(times.back()));
    VectorXd x = x0, next(x0.size());
    result.outputs = 1;
    if (!observer(0, times.front(), x)) { result.stopped_early = true; return result; }
    for (std::size_t k = 1; k < times.size(); ++k) {
      const double h = times[k] - times[k - 1];
      const Eigen::MatrixXd& E = exponential(h, same_step, result.stats);
      next.noalias() = E * x;
      x.swap(next);
      ++result.stats.steps;
      ++result.outputs;
      if (!observer(k, times[k], x)) { result.stopped_early = true; break; }
    }
    return result;
  }

 private:
  const Eigen::MatrixXd& exponential(double h, double same_step, IntegratorStatistics& stats) {
    for (const auto& [hc, E] : cache_)
      if (std::abs(h - hc) <= same_step) return E;
    ++stats.expm_evaluations;
    Eigen::MatrixXd Ah = A_ * h;
    cache_.emplace_back(h, Ah.exp());  // scaling and squaring with Pade 13 (Higham 2005)
    return cache_.back().second;
  }

  Eigen::MatrixXd A_;
  std::vector<std::pair<double, Eigen::MatrixXd>> cache_;
};

}  // namespace

// The tables' names are string literals, so their views are null-terminated.
const char* to_string(LinearSolverKind solver) { return enum_name(solver).data(); }

const char* to_string(IntegrationMethod method) { return enum_name(method).data(); }

std::unique_ptr<Integrator> make_cvode_integrator(const SparseMatrixCSR& A, const CvodeOptions& options) {
  return std::make_unique<CvodeIntegrator>(A, options);
}

std::unique_ptr<Integrator> make_sampled_cvode_integrator(SampledLinearSystem system, const CvodeOptions& options) {
  return std::make_unique<SampledCvodeIntegrator>(std::move(system), options);
}

std::unique_ptr<Integrator> make_exact_integrator(const SparseMatrixCSR& A) {
  return std::make_unique<ExactIntegrator>(A);
}

SamplePosition sample_position(double t, double anchor, double T) {
  const double ratio = (t - anchor) / T;
  const long n = std::lround(ratio);
  if (std::abs(ratio - static_cast<double>(n)) <= 1e-9 * std::max(1.0, ratio)) return {n, 0.0};
  const long below = static_cast<long>(std::floor(ratio));
  return {below, t - (anchor + static_cast<double>(below) * T)};
}

std::vector<double> output_times(double t_end, double dt) {
  if (!(std::isfinite(dt) && dt > 0.0)) throw std::invalid_argument("output_times: dt must be positive and finite");
  if (!(std::isfinite(t_end) && t_end >= 0.0)) throw std::invalid_argument("output_times: t_end must be >= 0 and finite");
  const double steps = t_end / dt;
  if (steps > kMaxOutputSteps)
    throw std::invalid_argument("output_times: t_end / dt exceeds kMaxOutputSteps (" + std::to_string(steps) + ")");
  const double whole = std::round(steps);
  const bool multiple = std::abs(steps - whole) <= 1e-9 * std::max(1.0, whole);
  const auto n = static_cast<std::size_t>(multiple ? whole : std::floor(steps));
  std::vector<double> times;
  times.reserve(n + 2);
  for (std::size_t k = 0; k <= n; ++k) times.push_back(static_cast<double>(k) * dt);
  if (multiple) times.back() = t_end;  // 1200 * 0.05 is 60 exactly here, but not for every dt
  else if (t_end > times.back()) times.push_back(t_end);
  return times;
}

}  // namespace formpursuit
