// The optimised serial N_Vector kernels (src/fast_nvector.cpp) against SUNDIALS' own serial
// operations, and a CVODE run with and without them.

#include <gtest/gtest.h>

#include <cstring>

#include <sundials/sundials_context.h>

#include <memory>

#include "ode/fast_nvector.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/design/design.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/ode/integrate.hpp"

namespace formpursuit {
namespace {

struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
using Vector = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;

class Context {
 public:
  Context() { SUNContext_Create(nullptr, &ctx_); }
  ~Context() { SUNContext_Free(&ctx_); }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  SUNContext get() const { return ctx_; }

 private:
  SUNContext ctx_{nullptr};
};

constexpr sunindextype kLength = 1001;  // odd: exercises the vectorised loops' remainders

/// Vectors drawn from one generator; `fast` carries our ops, `ref` the stock serial ops.
struct Pair {
  explicit Pair(const Context& ctx) : ref(N_VNew_Serial(kLength, ctx.get())), fast(N_VClone(ref.get())) {
    sundials::install_fast_vector_ops(fast.get());
  }
  Vector ref, fast;
};

void fill(N_Vector v, SplitMix64& rng, double lo, double hi) {
  for (sunindextype i = 0; i < kLength; ++i) NV_Ith_S(v, i) = rng.uniform(lo, hi);
}

bool same_bits(N_Vector a, N_Vector b) {
  return std::memcmp(NV_DATA_S(a), NV_DATA_S(b), sizeof(double) * kLength) == 0;
}

class FastVectorOps : public ::testing::Test {
 protected:
  FastVectorOps() : x(ctx), y(ctx), z(ctx) {
    SplitMix64 rng(42);
    fill(x.ref.get(), rng, -3.0, 3.0);
    fill(y.ref.get(), rng, 0.5, 2.0);  // away from 0: a divisor
    N_VScale_Serial(1.0, x.ref.get(), x.fast.get());
    N_VScale_Serial(1.0, y.ref.get(), y.fast.get());
  }
  Context ctx;
  Pair x, y, z;
};

// Every comparison is exact (memcmp / ==): the kernels perform the serial module's operations
// in its order, so no rounding tolerance is needed.
TEST_F(FastVectorOps, ElementwiseOpsAreBitwiseIdenticalToSerial) {
  auto* fx = x.fast->ops;
  const double coefficients[][2] = {{0.3, -1.7}, {0.7, 0.7}, {0.7, -0.7}, {1, 1}, {1, -1}, {-1, 1}, {-1, -1}, {1, 2.5}, {-3, -1}};
  for (const auto& ab : coefficients) {
    N_VLinearSum_Serial(ab[0], x.ref.get(), ab[1], y.ref.get(), z.ref.get());
    fx->nvlinearsum(ab[0], x.fast.get(), ab[1], y.fast.get(), z.fast.get());
    EXPECT_TRUE(same_bits(z.ref.get(), z.fast.get())) << "linearsum " << ab[0] << ", " << ab[1];
  }
  N_VScale_Serial(-0.37, x.ref.get(), z.ref.get());
  fx->nvscale(-0.37, x.fast.get(), z.fast.get());
  EXPECT_TRUE(same_bits(z.ref.get(), z.fast.get())) << "scale";
  N_VProd_Serial(x.ref.get(), y.ref.get(), z.ref.get());
  fx->nvprod(x.fast.get(), y.fast.get(), z.fast.get());
  EXPECT_TRUE(same_bits(z.ref.get(), z.fast.get())) << "prod";
  N_VDiv_Serial(x.ref.get(), y.ref.get(), z.ref.get());
  fx->nvdiv(x.fast.get(), y.fast.get(), z.fast.get());
  EXPECT_TRUE(same_bits(z.ref.get(), z.fast.get())) << "div";
  N_VAbs_Serial(x.ref.get(), z.ref.get());
  fx->nvabs(x.fast.get(), z.fast.get());
  EXPECT_TRUE(same_bits(z.ref.get(), z.fast.get())) << "abs";
  N_VInv_Serial(y.ref.get(), z.ref.get());
  fx->nvinv(y.fast.get(), z.fast.get());
  EXPECT_TRUE(same_bits(z.ref.get(), z.fast.get())) << "inv";
  N_VAddConst_Serial(x.ref.get(), 0.123, z.ref.get());
  fx->nvaddconst(x.fast.get(), 0.123, z.fast.get());
  EXPECT_TRUE(same_bits(z.ref.get(), z.fast.get())) << "addconst";
  N_VConst_Serial(2.75, z.ref.get());
  fx->nvconst(2.75, z.fast.get());
  EXPECT_TRUE(same_bits(z.ref.get(), z.fast.get())) << "const";
}

TEST_F(FastVectorOps, NormsAreBitwiseIdenticalToSerial) {
  EXPECT_EQ(N_VMaxNorm_Serial(x.ref.get()), x.fast->ops->nvmaxnorm(x.fast.get()));
  EXPECT_EQ(N_VDotProd_Serial(x.ref.get(), y.ref.get()), x.fast->ops->nvdotprod(x.fast.get(), y.fast.get()));
  EXPECT_EQ(N_VWrmsNorm_Serial(x.ref.get(), y.ref.get()), x.fast->ops->nvwrmsnorm(x.fast.get(), y.fast.get()));
}

TEST_F(FastVectorOps, FusedOpsMatchCvodesNonFusedFallback) {
  // The reference is what sundials_nvector.c computes when the fused op is absent.
  double c[3] = {0.4, 0.4, -1.3};
  N_Vector Xr[3] = {x.ref.get(), y.ref.get(), x.ref.get()};
  N_Vector Xf[3] = {x.fast.get(), y.fast.get(), x.fast.get()};
  for (int nvec = 1; nvec <= 3; ++nvec) {
    N_VScale_Serial(c[0], Xr[0], z.ref.get());
    for (int i = 1; i < nvec; ++i) N_VLinearSum_Serial(c[i], Xr[i], 1.0, z.ref.get(), z.ref.get());
    z.fast->ops->nvlinearcombination(nvec, c, Xf, z.fast.get());
    EXPECT_TRUE(same_bits(z.ref.get(), z.fast.get())) << "linearcombination " << nvec;
  }
  double a[1] = {-0.77};
  N_Vector Yr[1] = {y.ref.get()}, Zr[1] = {z.ref.get()}, Yf[1] = {y.fast.get()}, Zf[1] = {z.fast.get()};
  N_VLinearSum_Serial(a[0], x.ref.get(), 1.0, y.ref.get(), z.ref.get());
  z.fast->ops->nvscaleaddmulti(1, a, x.fast.get(), Yf, Zf);
  EXPECT_TRUE(same_bits(Zr[0], Zf[0])) << "scaleaddmulti";
  (void)Yr;
}

/// Runs CVODE on `scenario` over [0, t_end] with and without the kernels; exact equality is
/// expected because the kernels reproduce the serial module's arithmetic bit for bit.
void expect_identical_runs(const Scenario& scenario, double t_end) {
  const ClosedLoopSystem system(scenario, analyze_graph(scenario), design_network(scenario), Coordinates::physical);
  const SparseMatrixCSR& A = system.A();
  const Eigen::VectorXd x0 = system.initial_state();
  const std::vector<double> times = output_times(t_end, 0.5);
  auto run = [&](bool fast, Eigen::VectorXd& last) {
    CvodeOptions o;
    o.fast_vector_ops = fast;
    return make_cvode_integrator(A, o)->integrate(x0, times, [&](std::size_t, double, const auto& x) {
      last = x;
      return true;
    });
  };
  Eigen::VectorXd with, without;
  const IntegrationResult r1 = run(true, with), r0 = run(false, without);
  EXPECT_EQ(r1.stats.steps, r0.stats.steps);
  EXPECT_EQ(r1.stats.rhs_evals, r0.stats.rhs_evals);
  EXPECT_EQ(r1.stats.linear_setups, r0.stats.linear_setups);
  EXPECT_EQ((with - without).cwiseAbs().maxCoeff(), 0.0);
}

TEST(FastVectorOpsCvode, SameStepsAndBitwiseSameStateWithAndWithoutTheKernels) {
  GenerateOptions g;
  g.drones = 12;
  g.seers = 2;
  expect_identical_runs(generate_scenario(g), 5.0);
  expect_identical_runs(paper_scenario(), 60.0);  // rtol 1e-10: ~2500 steps
}

}  // namespace
}  // namespace formpursuit
