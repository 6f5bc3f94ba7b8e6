#pragma once
// Private RAII wrappers for the SUNDIALS 6.4 handles formpursuit uses, and the checks that
// turn every return code into a formpursuit::NumericalError naming the function and flag.
//
// Declaring members in the canonical order (context, vector, matrix, linear solver, cvode
// memory; cvRoberts_klu.c) makes C++ destroy them in the reverse order SUNDIALS requires.

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunlinsol/sunlinsol_spgmr.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <cstdlib>
#include <memory>
#include <string>
#include <type_traits>

#include "ode/fast_nvector.hpp"
#include "formpursuit/core/errors.hpp"

namespace formpursuit::sundials {

/// CVODE's name for a return flag (CVodeGetReturnFlagName mallocs the string).
inline std::string cvode_flag_name(long flag) {
  std::unique_ptr<char, decltype(&std::free)> name(CVodeGetReturnFlagName(flag), &std::free);
  return name ? std::string(name.get()) : "flag " + std::to_string(flag);
}

/// The CVLS interface's name for a return flag (CVodeGetLinReturnFlagName mallocs too).
inline std::string cvls_flag_name(long flag) {
  std::unique_ptr<char, decltype(&std::free)> name(CVodeGetLinReturnFlagName(flag), &std::free);
  return name ? std::string(name.get()) : "flag " + std::to_string(flag);
}

/// Throws NumericalError("function failed: FLAG_NAME[: detail]") for a negative CVODE flag.
/// Positive flags (CV_TSTOP_RETURN, CV_ROOT_RETURN, warnings) are successes.
inline void check_cvode(int flag, const char* function, const std::string& detail = {}) {
  if (flag >= 0) return;
  std::string msg = std::string(function) + " failed: " + cvode_flag_name(flag);
  if (!detail.empty()) msg += ": " + detail;
  throw NumericalError(msg);
}

/// As check_cvode for the CVLS functions (CVodeSetLinearSolver, CVodeSetLinSysFn, ...).
inline void check_cvls(int flag, const char* function) {
  if (flag != CVLS_SUCCESS) throw NumericalError(std::string(function) + " failed: " + cvls_flag_name(flag));
}

/// For the SUNDIALS functions that only return 0 on success (SUNContext, SUNLinSol).
inline void check_zero(int flag, const char* function) {
  if (flag != 0) throw NumericalError(std::string(function) + " failed with code " + std::to_string(flag));
}

/// For constructors that return NULL on failure.
template <class T>
T check_handle(T handle, const char* function) {
  if (handle == nullptr) throw NumericalError(std::string(function) + " failed (returned NULL: out of memory?)");
  return handle;
}

class Context {
 public:
  Context() { check_zero(SUNContext_Create(nullptr, &ctx_), "SUNContext_Create"); }
  ~Context() { if (ctx_) SUNContext_Free(&ctx_); }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  SUNContext get() const { return ctx_; }

 private:
  SUNContext ctx_{nullptr};
};

struct VectorDeleter { void operator()(N_Vector v) const { N_VDestroy(v); } };
struct MatrixDeleter { void operator()(SUNMatrix m) const { SUNMatDestroy(m); } };
struct LinearSolverDeleter { void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); } };
struct CvodeDeleter { void operator()(void* mem) const { CVodeFree(&mem); } };

using Vector = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using Matrix = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using LinearSolver = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinearSolverDeleter>;
using CvodeMemory = std::unique_ptr<void, CvodeDeleter>;

inline Vector make_serial_vector(sunindextype n, const Context& ctx) {
  return Vector(check_handle(N_VNew_Serial(n, ctx.get()), "N_VNew_Serial"));
}

inline Matrix make_csr_matrix(sunindextype n, sunindextype nnz, const Context& ctx) {
  return Matrix(check_handle(SUNSparseMatrix(n, n, nnz, CSR_MAT, ctx.get()), "SUNSparseMatrix"));
}

inline LinearSolver make_klu(N_Vector y, SUNMatrix A, const Context& ctx) {
  return LinearSolver(check_handle(SUNLinSol_KLU(y, A, ctx.get()), "SUNLinSol_KLU"));
}

inline LinearSolver make_spgmr(N_Vector y, int max_krylov, const Context& ctx) {
  return LinearSolver(check_handle(SUNLinSol_SPGMR(y, SUN_PREC_LEFT, max_krylov, ctx.get()), "SUNLinSol_SPGMR"));
}

inline CvodeMemory make_cvode(int lmm, const Context& ctx) {
  return CvodeMemory(check_handle(CVodeCreate(lmm, ctx.get()), "CVodeCreate"));
}

}  // namespace formpursuit::sundials
