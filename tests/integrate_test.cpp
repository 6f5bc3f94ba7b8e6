// Properties of the integrators on systems with closed-form solutions, the output grid, the
// error reporting, and the KLU reuse on the paper's closed loop.

#include <gtest/gtest.h>

#include <cmath>

#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/ode/integrate.hpp"

namespace formpursuit {
namespace {

using Eigen::VectorXd;

SparseMatrixCSR sparse(const Eigen::MatrixXd& M) { return M.sparseView(); }

/// x' = [[0, w], [-w, 0]] x: a pure rotation (eigenvalues +-w i), zero diagonal. It exercises
/// the explicit diagonal that M = I - gamma A needs and the modes on the imaginary axis,
/// where the target and formation modes of the protocol sit.
SparseMatrixCSR rotation(double w) {
  Eigen::Matrix2d R;
  R << 0, w, -w, 0;
  return sparse(R);
}

struct Recorded {
  std::vector<double> t;
  std::vector<VectorXd> x;
};

Observer record(Recorded& r) {
  return [&r](std::size_t, double t, const Eigen::Ref<const VectorXd>& x) {
    r.t.push_back(t);
    r.x.push_back(x);
    return true;
  };
}

TEST(OutputTimes, AreMultiplesOfDtWithoutDrift) {
  const std::vector<double> t = output_times(60.0, 0.05);
  ASSERT_EQ(t.size(), 1201u);
  for (std::size_t k = 0; k < t.size(); ++k) EXPECT_EQ(t[k], double(k) * 0.05);  // bit for bit
  EXPECT_EQ(t.back(), 60.0);
}

TEST(OutputTimes, AppendTEndWhenNotAMultiple) {
  const std::vector<double> t = output_times(1.0, 0.3);
  ASSERT_EQ(t.size(), 5u);
  EXPECT_DOUBLE_EQ(t[3], 0.9);
  EXPECT_EQ(t[4], 1.0);
  EXPECT_EQ(output_times(0.0, 0.1), std::vector<double>{0.0});
  EXPECT_THROW(output_times(1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(output_times(-1.0, 0.1), std::invalid_argument);
}

// The rotation by angle w t, for both CVODE families, rtol = atol = 1e-11 over 10 periods.
// On a neutrally stable mode local errors are not damped, so the global error grows
// linearly with the angle: bound 50 rtol per radian (measured BDF ~25, Adams less).
TEST(CvodeIntegrator, RotationMatchesClosedFormForBdfAndAdams) {
  for (IntegrationMethod m : {IntegrationMethod::bdf, IntegrationMethod::adams}) {
    CvodeOptions o;
    o.method = m;
    o.rtol = o.atol = 1e-11;
    auto integ = make_cvode_integrator(rotation(2.0), o);
    Recorded r;
    const IntegrationResult res = integ->integrate(VectorXd::Unit(2, 0), output_times(31.4, 0.1), record(r));
    EXPECT_EQ(res.outputs, r.t.size());
    for (std::size_t k = 0; k < r.t.size(); ++k) {
      const Eigen::Vector2d exact(std::cos(2.0 * r.t[k]), -std::sin(2.0 * r.t[k]));
      ASSERT_LE((r.x[k] - exact).lpNorm<Eigen::Infinity>(), 50 * o.rtol * (1.0 + 2.0 * r.t[k]))
          << to_string(m) << " t = " << r.t[k];
    }
    EXPECT_GT(res.stats.steps, 0);
    EXPECT_GT(res.stats.linear_setups, 0);
    EXPECT_EQ(res.stats.nonlinear_failures, 0);  // the Jacobian is exact: Newton converges
  }
}

// The exact propagator advances by expm(A dt): on the rotation it is exact to rounding
// (1e-12 after 1000 steps of a unitary map).
TEST(ExactIntegrator, RotationMatchesClosedForm) {
  auto integ = make_exact_integrator(rotation(2.0));
  Recorded r;
  const IntegrationResult res = integ->integrate(VectorXd::Unit(2, 0), output_times(100.0, 0.1), record(r));
  EXPECT_EQ(res.stats.expm_evaluations, 1);  // one exponential shared by every k dt step
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    const Eigen::Vector2d exact(std::cos(2.0 * r.t[k]), -std::sin(2.0 * r.t[k]));
    ASSERT_LE((r.x[k] - exact).lpNorm<Eigen::Infinity>(), 1e-12) << r.t[k];
  }
}

TEST(Integrators, ObserverCanStopTheRun) {
  std::vector<std::unique_ptr<Integrator>> integrators;
  integrators.push_back(make_cvode_integrator(rotation(1.0)));
  integrators.push_back(make_exact_integrator(rotation(1.0)));
  for (const auto& integ : integrators) {
    const IntegrationResult res = integ->integrate(
        VectorXd::Unit(2, 0), output_times(10.0, 1.0),
        [](std::size_t k, double, const Eigen::Ref<const VectorXd>&) { return k < 3; });
    EXPECT_TRUE(res.stopped_early) << integ->name();
    EXPECT_EQ(res.outputs, 4u) << integ->name();
  }
}

TEST(Integrators, RejectMismatchedInput) {
  auto integ = make_cvode_integrator(rotation(1.0));
  const Observer ignore = [](std::size_t, double, const Eigen::Ref<const VectorXd>&) { return true; };
  EXPECT_THROW(integ->integrate(VectorXd::Zero(3), {0.0, 1.0}, ignore), std::invalid_argument);
  EXPECT_THROW(integ->integrate(VectorXd::Zero(2), {0.0, 1.0, 1.0}, ignore), std::invalid_argument);
  EXPECT_THROW(make_cvode_integrator(SparseMatrixCSR(2, 3)), std::invalid_argument);
}

// A failure names the CVODE function and flag; with throw_on_failure = false it is reported
// in the result instead, with the statistics so far.
TEST(CvodeIntegrator, FailureNamesFunctionAndFlag) {
  CvodeOptions o;
  o.max_steps = 5;  // far too few for 100 periods in one output interval
  auto integ = make_cvode_integrator(rotation(6.0), o);
  const Observer ignore = [](std::size_t, double, const Eigen::Ref<const VectorXd>&) { return true; };
  try {
    integ->integrate(VectorXd::Unit(2, 0), {0.0, 100.0}, ignore);
    FAIL() << "expected NumericalError";
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("CVode"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("CV_TOO_MUCH_WORK"), std::string::npos) << e.what();
  }
  o.throw_on_failure = false;
  const IntegrationResult res = make_cvode_integrator(rotation(6.0), o)->integrate(VectorXd::Unit(2, 0), {0.0, 100.0}, ignore);
  EXPECT_TRUE(res.stopped_early);
  EXPECT_NE(res.failure.find("CV_TOO_MUCH_WORK"), std::string::npos);
  EXPECT_EQ(res.stats.steps, 5);
}

// A is constant, so M = I - gamma A changes only with gamma: on the paper's closed loop the
// KLU refactorisations must be a small fraction of the steps (measured ~40 per ~2500).
TEST(CvodeIntegrator, PaperReusesTheFactorisation) {
  const Scenario sc = paper_scenario();
  const ClosedLoopSystem sys(sc, analyze_graph(sc), design_network(sc), Coordinates::physical);
  auto integ = make_cvode_integrator(sys.A());
  const IntegrationResult res = integ->integrate(sys.initial_state(), output_times(60.0, 0.05),
                                                 [](std::size_t, double, const Eigen::Ref<const VectorXd>&) { return true; });
  EXPECT_EQ(res.outputs, 1201u);
  EXPECT_LT(res.stats.linear_setups * 20, res.stats.steps);
  EXPECT_EQ(res.stats.linear_setups, res.stats.linsys_evals);  // every setup went through our linsys
  EXPECT_EQ(res.stats.nonlinear_failures, 0);
}

}  // namespace
}  // namespace formpursuit
