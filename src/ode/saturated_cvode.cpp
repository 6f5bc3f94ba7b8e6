// Saturated CVODE: a linear loop whose inputs saturate (model.md section 12), integrated
// piece by piece. On each set S of saturated channels the loop is affine,
//     x' = A_S x + c_S,   A_S = A - sum_{c in S} b_c g_c^T,   c_S = sum_{c in S} b_c s_c limit_c,
// and CVODE integrates that piece with its exact Jacobian A_S (KLU on one fixed pattern: A's
// plus every b_c g_c^T). Two root functions per channel, g_c . x - limit_c and
// g_c . x + limit_c, locate the kinks; at a root the side s_c changes (by the root's
// direction) and CVODE is re-initialised there, so no step and no multistep history crosses
// a kink.

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "formpursuit/ode/integrate.hpp"
#include "formpursuit/core/format.hpp"
#include "ode/shifted_pattern.hpp"
#include "ode/sundials_wrappers.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::VectorXd;

/// The piecewise-affine right-hand side, its Jacobian on the fixed pattern and the roots.
class SaturatedOde {
 public:
  explicit SaturatedOde(SaturatedLinearSystem system)
      : A_(compressed(system.A)),
        channels_(std::move(system.channels)),
        on_kink_(std::move(system.on_kink)),
        pattern_(with_channel_pattern(A_, channels_), [](Index, Index) { return true; }),
        side_(channels_.size(), 0) {
    const Index n = A_.rows();
    for (const SaturationChannel& c : channels_) {
      if (!(std::isfinite(c.limit) && c.limit > 0.0))
        throw std::invalid_argument("make_saturated_cvode_integrator: every limit must be positive and finite");
      for (const auto& list : {&c.gain, &c.input})
        for (const auto& [j, v] : *list)
          if (j < 0 || j >= n || !std::isfinite(v))
            throw std::invalid_argument("make_saturated_cvode_integrator: a channel index is out of range");
    }
    // Where each channel's -b g^T lands among the pattern's values.
    positions_.resize(channels_.size());
    for (std::size_t c = 0; c < channels_.size(); ++c)
      for (const auto& [r, b] : channels_[c].input)
        for (const auto& [j, g] : channels_[c].gain) {
          std::size_t k = static_cast<std::size_t>(pattern_.row_ptr[static_cast<std::size_t>(r)]);
          const std::size_t end = static_cast<std::size_t>(pattern_.row_ptr[static_cast<std::size_t>(r) + 1]);
          while (k < end && pattern_.col_idx[k] != j) ++k;
          positions_[c].emplace_back(k, b * g);
        }
    jac_ = pattern_.a_values;
  }

  Index dim() const { return A_.rows(); }
  int roots() const { return static_cast<int>(2 * channels_.size()); }
  sunindextype nonzeros() const { return static_cast<sunindextype>(pattern_.nonzeros()); }

  double command(std::size_t c, const double* x) const {
    double u = 0.0;
    for (const auto& [j, g] : channels_[c].gain) u += g * x[j];
    return u;
  }

  /// The side of every channel from the state (|u| > limit: saturated), for the first piece.
  void set_sides(const double* x) {
    for (std::size_t c = 0; c < channels_.size(); ++c) {
      const double u = command(c, x);
      side_[c] = u > channels_[c].limit ? 1 : (u < -channels_[c].limit ? -1 : 0);
    }
    refresh_jacobian();
  }

  /// A root of channel c's function `which` (0: u - limit, 1: u + limit), crossed in
  /// direction dir (+1 rising, -1 falling): the new side.
  void cross(std::size_t c, int which, int dir, double t) {
    int& s = side_[c];
    if (which == 0) s = dir > 0 ? 1 : (s == 1 ? 0 : s);
    else s = dir < 0 ? -1 : (s == -1 ? 0 : s);
    if (on_kink_) on_kink_(t, c, s);
  }
  void refresh_jacobian() {
    jac_ = pattern_.a_values;
    for (std::size_t c = 0; c < channels_.size(); ++c)
      if (side_[c] != 0)
        for (const auto& [k, bg] : positions_[c]) jac_[k] -= bg;
  }

  void write_pattern(SUNMatrix M) const {
    std::copy(pattern_.row_ptr.begin(), pattern_.row_ptr.end(), SUNSparseMatrix_IndexPointers(M));
    std::copy(pattern_.col_idx.begin(), pattern_.col_idx.end(), SUNSparseMatrix_IndexValues(M));
  }

  static int rhs(sunrealtype, N_Vector y, N_Vector ydot, void* user_data) {
    const auto* self = static_cast<const SaturatedOde*>(user_data);
    const Index n = self->A_.rows();
    const double* xp = N_VGetArrayPointer(y);
    Eigen::Map<const VectorXd> x(xp, n);
    Eigen::Map<VectorXd> f(N_VGetArrayPointer(ydot), n);
    f.noalias() = self->A_ * x;
    // The piece's affine field (the side fixed for the whole piece: CVODE sees a smooth
    // system, and past a kink the root functions report it before any step is accepted).
    for (std::size_t c = 0; c < self->channels_.size(); ++c) {
      const int s = self->side_[c];
      if (s == 0) continue;
      const double d = s * self->channels_[c].limit - self->command(c, xp);
      for (const auto& [j, b] : self->channels_[c].input) f(j) += b * d;
    }
    return 0;
  }

  static int roots_fn(sunrealtype, N_Vector y, sunrealtype* g, void* user_data) {
    const auto* self = static_cast<const SaturatedOde*>(user_data);
    const double* xp = N_VGetArrayPointer(y);
    for (std::size_t c = 0; c < self->channels_.size(); ++c) {
      const double u = self->command(c, xp);
      g[2 * c] = u - self->channels_[c].limit;
      g[2 * c + 1] = u + self->channels_[c].limit;
    }
    return 0;
  }

  static int linsys(sunrealtype, N_Vector, N_Vector, SUNMatrix M, sunbooleantype, sunbooleantype* jcur,
                    sunrealtype gamma, void* user_data, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<SaturatedOde*>(user_data);
    ++self->linsys_calls;
    self->write_pattern(M);  // SUNMatZero_Sparse may clear the index arrays (integrate.cpp)
    double* out = SUNSparseMatrix_Data(M);
    for (std::size_t k = 0; k < self->jac_.size(); ++k) out[k] = -gamma * self->jac_[k];
    for (auto k : self->pattern_.diag_pos) out[static_cast<std::size_t>(k)] += 1.0;
    *jcur = SUNTRUE;  // the piece's Jacobian is exact and constant
    return 0;
  }

  static void error_handler(int code, const char*, const char* function, char* msg, void* user_data) {
    if (code >= 0) return;
    static_cast<SaturatedOde*>(user_data)->last_error = std::string(function) + ": " + msg;
  }

  long linsys_calls{0};
  std::string last_error;

 private:
  static SparseMatrixCSR compressed(const SparseMatrixCSR& A) {
    if (A.rows() != A.cols()) throw std::invalid_argument("make_saturated_cvode_integrator: A must be square");
    SparseMatrixCSR C = A;
    C.makeCompressed();
    return C;
  }
  /// A's entries plus an explicit (zero) entry at every (b row, g column) of a channel.
  static SparseMatrixCSR with_channel_pattern(const SparseMatrixCSR& A, const std::vector<SaturationChannel>& channels) {
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(static_cast<std::size_t>(A.nonZeros()));
    for (Index i = 0; i < A.outerSize(); ++i)
      for (SparseMatrixCSR::InnerIterator it(A, i); it; ++it) t.emplace_back(static_cast<int>(i), it.col(), it.value());
    for (const SaturationChannel& c : channels)
      for (const auto& [r, b] : c.input)
        for (const auto& [j, g] : c.gain)
          if (r >= 0 && r < A.rows() && j >= 0 && j < A.cols()) t.emplace_back(static_cast<int>(r), static_cast<int>(j), 0.0);
    SparseMatrixCSR P(A.rows(), A.cols());
    P.setFromTriplets(t.begin(), t.end());  // duplicates summed (A + 0 = A); zeros kept
    P.makeCompressed();
    return P;
  }

  SparseMatrixCSR A_;
  std::vector<SaturationChannel> channels_;
  std::function<void(double, std::size_t, int)> on_kink_;
  detail::ShiftedPattern<sunindextype> pattern_;
  std::vector<std::vector<std::pair<std::size_t, double>>> positions_;
  std::vector<int> side_;
  std::vector<double> jac_;
};

void add_counters(IntegratorStatistics& total, void* mem) {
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
  total.steps += s.steps;
  total.rhs_evals += s.rhs_evals;
  total.linear_setups += s.linear_setups;
  total.error_test_failures += s.error_test_failures;
  total.nonlinear_iterations += s.nonlinear_iterations;
  total.nonlinear_failures += s.nonlinear_failures;
  if (s.steps > 0) {
    total.last_order = s.last_order;
    total.last_step = s.last_step;
  }
}

class SaturatedCvodeIntegrator final : public Integrator {
 public:
  SaturatedCvodeIntegrator(SaturatedLinearSystem system, const CvodeOptions& options)
      : ode_(std::move(system)), options_(options) {
    if (options_.linear_solver != LinearSolverKind::klu)
      throw std::invalid_argument("make_saturated_cvode_integrator: only the KLU linear solver is supported");
  }

  std::string name() const override {
    return options_.method == IntegrationMethod::bdf ? "cvode-bdf-saturated" : "cvode-adams-saturated";
  }

  IntegrationResult integrate(const Eigen::Ref<const VectorXd>& x0, const std::vector<double>& times,
                              const Observer& observer) override;

 private:
  SaturatedOde ode_;
  CvodeOptions options_;
};

IntegrationResult SaturatedCvodeIntegrator::integrate(const Eigen::Ref<const VectorXd>& x0,
                                                      const std::vector<double>& times, const Observer& observer) {
  using namespace sundials;
  const Index n = ode_.dim();
  if (x0.size() != n) throw std::invalid_argument("integrate: x0 has the wrong size");
  if (times.empty()) throw std::invalid_argument("integrate: no output times");
  for (std::size_t k = 1; k < times.size(); ++k)
    if (!(times[k] > times[k - 1])) throw std::invalid_argument("integrate: output times must increase strictly");
  ode_.linsys_calls = 0;
  ode_.last_error.clear();

  // Declaration order = SUNDIALS' creation order (sundials_wrappers.hpp).
  Context ctx;
  Vector y = make_serial_vector(n, ctx);
  if (options_.fast_vector_ops) install_fast_vector_ops(y.get());
  Eigen::Map<VectorXd> state(N_VGetArrayPointer(y.get()), n);
  state = x0;
  ode_.set_sides(state.data());
  Matrix M = make_csr_matrix(n, ode_.nonzeros(), ctx);
  ode_.write_pattern(M.get());
  LinearSolver LS = make_klu(y.get(), M.get(), ctx);
  CvodeMemory mem = make_cvode(options_.method == IntegrationMethod::bdf ? CV_BDF : CV_ADAMS, ctx);
  void* cv = mem.get();
  std::string& err = ode_.last_error;
  check_cvode(CVodeSetErrHandlerFn(cv, &SaturatedOde::error_handler, &ode_), "CVodeSetErrHandlerFn");
  check_cvode(CVodeInit(cv, &SaturatedOde::rhs, times.front(), y.get()), "CVodeInit", err);
  check_cvode(CVodeSStolerances(cv, options_.rtol, options_.atol), "CVodeSStolerances", err);
  check_cvode(CVodeSetUserData(cv, &ode_), "CVodeSetUserData");
  check_cvode(CVodeSetMaxNumSteps(cv, options_.max_steps), "CVodeSetMaxNumSteps", err);
  if (options_.max_order > 0) check_cvode(CVodeSetMaxOrd(cv, options_.max_order), "CVodeSetMaxOrd", err);
  check_cvls(CVodeSetLinearSolver(cv, LS.get(), M.get()), "CVodeSetLinearSolver");
  check_cvls(CVodeSetLinSysFn(cv, &SaturatedOde::linsys), "CVodeSetLinSysFn");
  check_cvls(CVodeSetJacEvalFrequency(cv, std::numeric_limits<long>::max() / 2), "CVodeSetJacEvalFrequency");
  check_cvode(CVodeSetLSetupFrequency(cv, options_.lsetup_frequency), "CVodeSetLSetupFrequency", err);
  if (ode_.roots() > 0) check_cvode(CVodeRootInit(cv, ode_.roots(), &SaturatedOde::roots_fn), "CVodeRootInit", err);
  check_cvode(CVodeSetStopTime(cv, times.back()), "CVodeSetStopTime", err);

  IntegrationResult result;
  std::vector<int> found(static_cast<std::size_t>(ode_.roots()));
  auto finish = [&] {
    add_counters(result.stats, cv);
    result.stats.linsys_evals = ode_.linsys_calls;
    return result;
  };
  result.outputs = 1;
  if (!observer(0, times.front(), state)) {
    result.stopped_early = true;
    return finish();
  }
  double t = times.front();
  for (std::size_t k = 1; k < times.size(); ++k) {
    const double tout = times[k];
    // A kink closer to tout than CVODE can resolve (a few ulp) leaves the state at tout.
    while (tout - t > 8.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(tout))) {
      sunrealtype tret = t;
      const int flag = CVode(cv, tout, y.get(), &tret, CV_NORMAL);
      if (flag < 0) {
        std::string detail = "integrating to t = " + format_exact(tout) + " (reached " + format_exact(tret) + ")";
        if (!err.empty()) detail += "; " + err;
        if (options_.throw_on_failure) check_cvode(flag, "CVode", detail);
        result.failure = "CVode failed: " + cvode_flag_name(flag) + ": " + detail;
        result.stopped_early = true;
        return finish();
      }
      t = tret;
      if (flag != CV_ROOT_RETURN) {
        t = tout;
        break;
      }
      check_cvode(CVodeGetRootInfo(cv, found.data()), "CVodeGetRootInfo", err);
      for (std::size_t r = 0; r < found.size(); ++r)
        if (found[r] != 0) ode_.cross(r / 2, static_cast<int>(r % 2), found[r], t);
      ode_.refresh_jacobian();
      // y holds the state at the root (CVODE's interpolant): the next piece starts there.
      add_counters(result.stats, cv);
      ++result.stats.restarts;
      check_cvode(CVodeReInit(cv, t, y.get()), "CVodeReInit", err);
      check_cvode(CVodeSetStopTime(cv, times.back()), "CVodeSetStopTime", err);
    }
    ++result.outputs;
    if (!observer(k, tout, state)) {
      result.stopped_early = true;
      break;
    }
  }
  return finish();
}

}  // namespace

std::unique_ptr<Integrator> make_saturated_cvode_integrator(SaturatedLinearSystem system, const CvodeOptions& options) {
  return std::make_unique<SaturatedCvodeIntegrator>(std::move(system), options);
}

}  // namespace formpursuit
