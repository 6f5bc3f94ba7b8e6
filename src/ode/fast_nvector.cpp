// Optimised kernels for the hot operations of SUNDIALS' serial N_Vector (see
// fast_nvector.hpp, install_fast_vector_ops, and docs/performance.md).
//
// Debian's SUNDIALS 6.4.1 is built without optimisation, so its element loops run at -O0
// speed. These replacements are compiled with our flags (-O3 in Release) and reproduce the
// serial module's arithmetic operation for operation: the same products and sums in the same
// order per element, including N_VLinearSum's special cases a == b -> a (x + y) and
// a == -b -> a (x - y), and the reductions summed in index order. Results are therefore
// bitwise identical and CVODE takes exactly the same steps.
//
// The fused operations reproduce what CVODE computes *without* them (the generic fallbacks in
// sundials_nvector.c: N_VScale then N_VLinearSum(c_i, X_i, 1, z, z) for a linear
// combination), because the serial vector ships with fused ops disabled and the results must
// not change when the kernels are switched on.

#include <cmath>

#include "ode/fast_nvector.hpp"

namespace formpursuit::sundials {
namespace {

using Real = sunrealtype;

sunindextype length(N_Vector v) { return NV_LENGTH_S(v); }
Real* data(N_Vector v) { return NV_DATA_S(v); }

void linear_sum(Real a, N_Vector x, Real b, N_Vector y, N_Vector z) {
  const sunindextype n = length(x);
  const Real* xd = data(x);
  const Real* yd = data(y);
  Real* zd = data(z);
  // The serial module handles +-1 coefficients first; those give the same bits as the
  // general formula. Its scaled sum and difference (a == b, a == -b) round differently.
  const bool unit = a == 1.0 || a == -1.0 || b == 1.0 || b == -1.0;
  if (!unit && a == b) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * (xd[i] + yd[i]);
  } else if (!unit && a == -b) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * (xd[i] - yd[i]);
  } else {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
  }
}

void scale(Real c, N_Vector x, N_Vector z) {
  const sunindextype n = length(x);
  const Real* xd = data(x);
  Real* zd = data(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = c * xd[i];
}

void constant(Real c, N_Vector z) {
  const sunindextype n = length(z);
  Real* zd = data(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = c;
}

template <class Op>
void binary(N_Vector x, N_Vector y, N_Vector z, Op op) {
  const sunindextype n = length(x);
  const Real* xd = data(x);
  const Real* yd = data(y);
  Real* zd = data(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = op(xd[i], yd[i]);
}

template <class Op>
void unary(N_Vector x, N_Vector z, Op op) {
  const sunindextype n = length(x);
  const Real* xd = data(x);
  Real* zd = data(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = op(xd[i]);
}

void prod(N_Vector x, N_Vector y, N_Vector z) { binary(x, y, z, [](Real a, Real b) { return a * b; }); }
void div(N_Vector x, N_Vector y, N_Vector z) { binary(x, y, z, [](Real a, Real b) { return a / b; }); }
void abs(N_Vector x, N_Vector z) { unary(x, z, [](Real a) { return std::abs(a); }); }
void inv(N_Vector x, N_Vector z) { unary(x, z, [](Real a) { return 1.0 / a; }); }
void add_const(N_Vector x, Real b, N_Vector z) { unary(x, z, [b](Real a) { return a + b; }); }

Real max_norm(N_Vector x) {
  const sunindextype n = length(x);
  const Real* xd = data(x);
  Real m = 0.0;
  for (sunindextype i = 0; i < n; ++i) m = std::max(m, std::abs(xd[i]));
  return m;
}

Real dot_prod(N_Vector x, N_Vector y) {
  const sunindextype n = length(x);
  const Real* xd = data(x);
  const Real* yd = data(y);
  Real sum = 0.0;  // index order, as the serial module (GMRES' Gram-Schmidt calls it most)
  for (sunindextype i = 0; i < n; ++i) sum += xd[i] * yd[i];
  return sum;
}

Real wrms_norm(N_Vector x, N_Vector w) {
  const sunindextype n = length(x);
  const Real* xd = data(x);
  const Real* wd = data(w);
  Real sum = 0.0;  // index order, as the serial module (no reassociation: exact same bits)
  for (sunindextype i = 0; i < n; ++i) {
    const Real p = xd[i] * wd[i];
    sum += p * p;
  }
  return std::sqrt(sum / static_cast<Real>(n));
}

int linear_combination(int nvec, Real* c, N_Vector* X, N_Vector z) {
  if (nvec == 1) {
    scale(c[0], X[0], z);
    return 0;
  }
  // Fallback arithmetic: z = c0 X0, then z += c_i X_i in order; one pass over memory.
  const sunindextype n = length(z);
  Real* zd = data(z);
  for (sunindextype j = 0; j < n; ++j) {
    Real s = c[0] * data(X[0])[j];
    for (int i = 1; i < nvec; ++i) s += c[i] * data(X[i])[j];
    zd[j] = s;
  }
  return 0;
}

int scale_add_multi(int nvec, Real* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  const sunindextype n = length(x);
  const Real* xd = data(x);
  for (int i = 0; i < nvec; ++i) {
    const Real* yd = data(Y[i]);
    Real* zd = data(Z[i]);
    for (sunindextype j = 0; j < n; ++j) zd[j] = a[i] * xd[j] + yd[j];
  }
  return 0;
}

int scale_vector_array(int nvec, Real* c, N_Vector* X, N_Vector* Z) {
  for (int i = 0; i < nvec; ++i) scale(c[i], X[i], Z[i]);
  return 0;
}

int linear_sum_vector_array(int nvec, Real a, N_Vector* X, Real b, N_Vector* Y, N_Vector* Z) {
  for (int i = 0; i < nvec; ++i) linear_sum(a, X[i], b, Y[i], Z[i]);
  return 0;
}

int const_vector_array(int nvec, Real c, N_Vector* Z) {
  for (int i = 0; i < nvec; ++i) constant(c, Z[i]);
  return 0;
}

}  // namespace

void install_fast_vector_ops(N_Vector v) {
  N_Vector_Ops ops = v->ops;
  ops->nvlinearsum = linear_sum;
  ops->nvconst = constant;
  ops->nvprod = prod;
  ops->nvdiv = div;
  ops->nvscale = scale;
  ops->nvabs = abs;
  ops->nvinv = inv;
  ops->nvaddconst = add_const;
  ops->nvdotprod = dot_prod;
  ops->nvmaxnorm = max_norm;
  ops->nvwrmsnorm = wrms_norm;
  ops->nvlinearcombination = linear_combination;
  ops->nvscaleaddmulti = scale_add_multi;
  ops->nvscalevectorarray = scale_vector_array;
  ops->nvlinearsumvectorarray = linear_sum_vector_array;
  ops->nvconstvectorarray = const_vector_array;
}

}  // namespace formpursuit::sundials
