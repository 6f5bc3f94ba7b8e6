#include "formpursuit/integrate.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "formpursuit/errors.hpp"
#include "sundials_wrappers.hpp"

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

std::string format_time(double t) {
  std::ostringstream s;
  s.precision(17);
  s << t;
  return s.str();
}

// ---------------------------------------------------------------------------------------
// CVODE

class CvodeIntegrator final : public Integrator {
 public:
  CvodeIntegrator(const SparseMatrixCSR& A, const CvodeOptions& options) : A_(A), options_(options) {
    check_square(A_, "make_cvode_integrator");
    A_.makeCompressed();
    build_pattern();
  }

  std::string name() const override {
    return options_.method == IntegrationMethod::bdf ? "cvode-bdf" : "cvode-adams";
  }

  IntegrationResult integrate(const Eigen::Ref<const VectorXd>& x0, const std::vector<double>& times,
                              const Observer& observer) override;

 private:
  /// The pattern of M = I - gamma A: A's pattern plus the whole diagonal, explicit even where
  /// A's diagonal is zero (KLU pivots on it), sorted column indices within each row.
  void build_pattern();

  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data);
  static int linsys(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix M, sunbooleantype jok,
                    sunbooleantype* jcur, sunrealtype gamma, void* user_data, N_Vector, N_Vector, N_Vector);
  static void error_handler(int code, const char* module, const char* function, char* msg, void* user_data);

  IntegratorStatistics collect_statistics(void* mem) const;

  SparseMatrixCSR A_;
  CvodeOptions options_;
  std::vector<sunindextype> row_ptr_, col_idx_, diag_pos_;
  std::vector<double> a_values_;  ///< A on the pattern of M (0 on the added diagonal)
  long linsys_calls_{0};
  std::string last_error_;
};

void CvodeIntegrator::build_pattern() {
  const Index n = A_.rows();
  row_ptr_.assign(static_cast<std::size_t>(n + 1), 0);
  col_idx_.clear();
  a_values_.clear();
  diag_pos_.assign(static_cast<std::size_t>(n), -1);
  col_idx_.reserve(static_cast<std::size_t>(A_.nonZeros() + n));
  a_values_.reserve(col_idx_.capacity());
  for (Index i = 0; i < n; ++i) {
    bool diag_done = false;
    auto push = [&](Index j, double v) {
      if (j == i) diag_pos_[static_cast<std::size_t>(i)] = static_cast<sunindextype>(col_idx_.size());
      col_idx_.push_back(static_cast<sunindextype>(j));
      a_values_.push_back(v);
    };
    // Eigen keeps compressed inner indices sorted; merge the diagonal in its place.
    for (SparseMatrixCSR::InnerIterator it(A_, i); it; ++it) {
      if (!diag_done && it.col() >= i) {
        if (it.col() > i) push(i, 0.0);
        diag_done = true;
      }
      push(it.col(), it.value());
    }
    if (!diag_done) push(i, 0.0);
    row_ptr_[static_cast<std::size_t>(i + 1)] = static_cast<sunindextype>(col_idx_.size());
  }
}

int CvodeIntegrator::rhs(sunrealtype, N_Vector y, N_Vector ydot, void* user_data) {
  const auto* self = static_cast<const CvodeIntegrator*>(user_data);
  const Index n = self->A_.rows();
  Eigen::Map<const VectorXd> x(N_VGetArrayPointer(y), n);
  Eigen::Map<VectorXd> f(N_VGetArrayPointer(ydot), n);
  f.noalias() = self->A_ * x;  // CSR mat-vec, one pass over the nonzeros
  return 0;
}

int CvodeIntegrator::linsys(sunrealtype, N_Vector, N_Vector, SUNMatrix M, sunbooleantype,
                            sunbooleantype* jcur, sunrealtype gamma, void* user_data, N_Vector, N_Vector,
                            N_Vector) {
  auto* self = static_cast<CvodeIntegrator*>(user_data);
  ++self->linsys_calls_;
  // The whole pattern is rewritten every time: SUNDIALS 6.4's SUNMatZero_Sparse (which other
  // code paths may call) clears the index arrays too. Copying nnz + n + 1 integers is cheap
  // next to the refactorisation that follows.
  std::copy(self->row_ptr_.begin(), self->row_ptr_.end(), SUNSparseMatrix_IndexPointers(M));
  std::copy(self->col_idx_.begin(), self->col_idx_.end(), SUNSparseMatrix_IndexValues(M));
  double* data = SUNSparseMatrix_Data(M);
  const std::size_t nnz = self->a_values_.size();
  for (std::size_t k = 0; k < nnz; ++k) data[k] = -gamma * self->a_values_[k];
  for (sunindextype k : self->diag_pos_) data[k] += 1.0;
  // The Jacobian is A, exact and constant: it is always current, so on a Newton failure
  // CVODE should shrink the step rather than ask for a "fresh" Jacobian.
  *jcur = SUNTRUE;
  return 0;
}

void CvodeIntegrator::error_handler(int code, const char*, const char* function, char* msg, void* user_data) {
  if (code >= 0) return;  // warnings (e.g. t + h == t) are not failures; the flags say what matters
  auto* self = static_cast<CvodeIntegrator*>(user_data);
  self->last_error_ = std::string(function) + ": " + msg;
}

IntegratorStatistics CvodeIntegrator::collect_statistics(void* mem) const {
  using sundials::check_cvode;
  IntegratorStatistics s;
  check_cvode(CVodeGetNumSteps(mem, &s.steps), "CVodeGetNumSteps");
  check_cvode(CVodeGetNumRhsEvals(mem, &s.rhs_evals), "CVodeGetNumRhsEvals");
  check_cvode(CVodeGetNumLinSolvSetups(mem, &s.linear_setups), "CVodeGetNumLinSolvSetups");
  check_cvode(CVodeGetNumErrTestFails(mem, &s.error_test_failures), "CVodeGetNumErrTestFails");
  check_cvode(CVodeGetNumNonlinSolvIters(mem, &s.nonlinear_iterations), "CVodeGetNumNonlinSolvIters");
  check_cvode(CVodeGetNumNonlinSolvConvFails(mem, &s.nonlinear_failures), "CVodeGetNumNonlinSolvConvFails");
  check_cvode(CVodeGetLastOrder(mem, &s.last_order), "CVodeGetLastOrder");
  check_cvode(CVodeGetLastStep(mem, &s.last_step), "CVodeGetLastStep");
  s.linsys_evals = linsys_calls_;
  return s;
}

IntegrationResult CvodeIntegrator::integrate(const Eigen::Ref<const VectorXd>& x0, const std::vector<double>& times,
                                             const Observer& observer) {
  using namespace sundials;
  const Index n = A_.rows();
  check_times(x0, n, times);
  linsys_calls_ = 0;
  last_error_.clear();

  IntegrationResult result;
  // Declaration order = creation order; destruction runs in reverse (cvode memory first).
  Context ctx;
  Vector y = make_serial_vector(n, ctx);
  if (options_.fast_vector_ops) install_fast_vector_ops(y.get());  // before CVodeInit clones y
  Eigen::Map<VectorXd> ymap(N_VGetArrayPointer(y.get()), n);
  ymap = x0;
  CvodeMemory mem = make_cvode(options_.method == IntegrationMethod::bdf ? CV_BDF : CV_ADAMS, ctx);
  void* cv = mem.get();
  check_cvode(CVodeSetErrHandlerFn(cv, &CvodeIntegrator::error_handler, this), "CVodeSetErrHandlerFn");
  check_cvode(CVodeInit(cv, &CvodeIntegrator::rhs, times.front(), y.get()), "CVodeInit", last_error_);
  check_cvode(CVodeSStolerances(cv, options_.rtol, options_.atol), "CVodeSStolerances", last_error_);
  check_cvode(CVodeSetUserData(cv, this), "CVodeSetUserData");
  check_cvode(CVodeSetMaxNumSteps(cv, options_.max_steps), "CVodeSetMaxNumSteps", last_error_);
  if (options_.max_order > 0) check_cvode(CVodeSetMaxOrd(cv, options_.max_order), "CVodeSetMaxOrd", last_error_);
  // Never step past the last output time (a diverging system would otherwise be
  // integrated further than asked).
  check_cvode(CVodeSetStopTime(cv, times.back()), "CVodeSetStopTime", last_error_);

  Matrix M = make_csr_matrix(n, static_cast<sunindextype>(a_values_.size()), ctx);
  std::copy(row_ptr_.begin(), row_ptr_.end(), SUNSparseMatrix_IndexPointers(M.get()));
  std::copy(col_idx_.begin(), col_idx_.end(), SUNSparseMatrix_IndexValues(M.get()));
  LinearSolver LS = make_klu(y.get(), M.get(), ctx);
  check_cvls(CVodeSetLinearSolver(cv, LS.get(), M.get()), "CVodeSetLinearSolver");
  check_cvls(CVodeSetLinSysFn(cv, &CvodeIntegrator::linsys), "CVodeSetLinSysFn");
  // With our own linear-system function "Jacobian evaluation" only means "jok = false";
  // A never changes, so never ask for one on a schedule.
  check_cvls(CVodeSetJacEvalFrequency(cv, std::numeric_limits<long>::max() / 2), "CVodeSetJacEvalFrequency");
  check_cvode(CVodeSetLSetupFrequency(cv, options_.lsetup_frequency), "CVodeSetLSetupFrequency", last_error_);

  if (!observer(0, times.front(), ymap)) {
    result.stopped_early = true;
    result.outputs = 1;
    result.stats = collect_statistics(cv);
    return result;
  }
  result.outputs = 1;
  for (std::size_t k = 1; k < times.size(); ++k) {
    sunrealtype tret = times[k - 1];
    const int flag = CVode(cv, times[k], y.get(), &tret, CV_NORMAL);
    if (flag < 0) {
      std::string detail = "integrating to t = " + format_time(times[k]) + " (reached " + format_time(tret) + ")";
      if (!last_error_.empty()) detail += "; " + last_error_;
      if (options_.throw_on_failure) check_cvode(flag, "CVode", detail);
      result.failure = "CVode failed: " + cvode_flag_name(flag) + ": " + detail;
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
  result.stats = collect_statistics(cv);
  return result;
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

const char* to_string(IntegrationMethod method) {
  return method == IntegrationMethod::bdf ? "bdf" : "adams";
}

std::unique_ptr<Integrator> make_cvode_integrator(const SparseMatrixCSR& A, const CvodeOptions& options) {
  return std::make_unique<CvodeIntegrator>(A, options);
}

std::unique_ptr<Integrator> make_exact_integrator(const SparseMatrixCSR& A) {
  return std::make_unique<ExactIntegrator>(A);
}

std::vector<double> output_times(double t_end, double dt) {
  if (!(std::isfinite(dt) && dt > 0.0)) throw std::invalid_argument("output_times: dt must be positive and finite");
  if (!(std::isfinite(t_end) && t_end >= 0.0)) throw std::invalid_argument("output_times: t_end must be >= 0 and finite");
  const double steps = t_end / dt;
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
