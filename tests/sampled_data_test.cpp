// Properties of the sampled-data law (model.md section 9): the ZOH controller, the exact
// one-period transition against a literal sample-by-sample loop, its spectrum, the largest
// stable period, and first-order convergence to the continuous loop as T -> 0.

#include <gtest/gtest.h>

#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>

#include "formpursuit/certification.hpp"
#include "formpursuit/closed_loop_system.hpp"
#include "formpursuit/exosystem.hpp"
#include "formpursuit/integrate.hpp"
#include "formpursuit/sampled_data.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Paper {
  Scenario scenario{paper_scenario()};
  NetworkCertificate cert{certify_network(scenario)};
  ClosedLoopSystem system{scenario, cert.graph, cert.design, Coordinates::physical};
  MatrixXd Ad(double T) const { return sampled_transition(scenario, cert.graph, cert.design, system, T); }
};

TEST(SampledData, ZeroOrderHoldControllerSatisfiesItsDefiningIdentities) {
  const Paper p;
  const DroneDesign& d = p.cert.design.drones[1];
  const double T = 0.01;
  const DiscreteController c = discretise_controller(d, T);
  const MatrixXd I = MatrixXd::Identity(d.Gc.rows(), d.Gc.rows());
  // Gc_d = expm(Gc T) and Gc Gin_d = (Gc_d - I) Gin (the ZOH integral, without inverting Gc);
  // entries O(10), products of Pade-13 exponentials: rounding only.
  EXPECT_LT((c.Gc_d - (d.Gc * T).exp()).norm(), 1e-12);
  EXPECT_LT((d.Gc * c.Gin_d - (c.Gc_d - I) * d.Gin).norm(), 1e-11);
}

/// The sampled loop written out literally, drone by drone, for `steps` periods.
VectorXd literal_sampled_run(const Paper& p, double T, int steps) {
  const Scenario& s = p.scenario;
  const StateLayout& L = p.system.layout();
  const MatrixXd A = MatrixXd(p.system.A());
  const MatrixXd Pi = target_Pi(1);
  VectorXd x = p.system.initial_state();
  for (int k = 0; k < steps; ++k) {
    VectorXd next = x;
    const VectorXd f = A * x;  // the continuous right-hand side, for the Euler estimators
    const VectorXd v0 = x.segment(L.v0, 6);
    for (std::size_t i = 0; i < s.drones.size(); ++i) {
      const auto& o = L.drones[i];
      const DroneDesign& d = p.cert.design.drones[i];
      const Drone& dr = s.drones[i];
      next.segment(o.eta, 3) = x.segment(o.eta, 3) + T * f.segment(o.eta, 3);
      if (o.theta >= 0) next.segment(o.theta, 6) = x.segment(o.theta, 6) + T * f.segment(o.theta, 6);
      const VectorXd h = x.segment(o.h, 3);
      const VectorXd ehat = o.theta < 0 ? VectorXd(x.segment(o.x, 3) - Pi * v0 - dr.formation.phi * h)
                                        : VectorXd(x.segment(o.eta, 3) - Pi * x.segment(o.theta, 6) - dr.formation.phi * h);
      const DiscreteController c = discretise_controller(d, T);
      next.segment(o.z, o.z_dim) = c.Gc_d * x.segment(o.z, o.z_dim) + c.Gin_d * ehat;
      // The drone under the held u = K z(k): expm of the augmented [[A_i, B u], [0, 0]].
      MatrixXd M = MatrixXd::Zero(7, 7);
      M.topLeftCorner(6, 6) = drone_A(dr.k_nominal + dr.w);
      M.block(0, 6, 6, 1) = drone_B() * (d.K * x.segment(o.z, o.z_dim));
      VectorXd xi(7);
      xi << x.segment(o.x, 6), 1.0;
      next.segment(o.x, 6) = ((M * T).exp() * xi).head(6);
      next.segment(o.h, 3) = (dr.formation.Phi * T).exp() * h;
    }
    next.segment(L.v0, 6) = (target_Ups(1) * T).exp() * v0;
    x = next;
  }
  return x;
}

TEST(SampledData, TransitionIsTheLiteralSampleBySampleLoop) {
  const Paper p;
  const double T = 0.01;
  const int steps = 300;
  const MatrixXd Ad = p.Ad(T);
  VectorXd x = p.system.initial_state();
  for (int k = 0; k < steps; ++k) x = Ad * x;
  const VectorXd ref = literal_sampled_run(p, T, steps);
  // |x| ~ 600 over 3 s; both are products of 300 exact-to-rounding maps: 1e-10 relative.
  EXPECT_LT((x - ref).lpNorm<Eigen::Infinity>(), 1e-10 * ref.lpNorm<Eigen::Infinity>());
}

TEST(SampledData, SpectralRadiusIsTheTransitionsWithoutNeutralModes) {
  const Paper p;
  for (double T : {0.01, 0.02}) {
    const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(p.Ad(T), false).eigenvalues();
    double rho = 0.0;
    for (Index k = 0; k < ev.size(); ++k)  // exosystem (unit circle) and consensus-zero (1) modes
      if (std::abs(std::abs(ev(k)) - 1.0) > 1e-6) rho = std::max(rho, std::abs(ev(k)));
    // Eigenvalues of a 144 x 144 nonnormal matrix: 1e-8 is well above their rounding.
    EXPECT_NEAR(sampled_stability(p.scenario, p.cert, T).spectral_radius, rho, 1e-8) << "T = " << T;
  }
}

TEST(SampledData, LargestStablePeriodSeparatesStableFromUnstable) {
  const Paper p;
  const double T_max = largest_stable_period(p.scenario, p.cert);
  EXPECT_TRUE(sampled_stability(p.scenario, p.cert, 0.999 * T_max).stable());
  EXPECT_FALSE(sampled_stability(p.scenario, p.cert, 1.001 * T_max).stable());
  EXPECT_TRUE(sampled_stability(p.scenario, p.cert, 0.01).stable());  // the paper's HIL period
  // Forward Euler of the theta estimator (|lambda| up to 68.7) alone needs T < 2 / 68.7.
  EXPECT_LT(T_max, 2.0 / 68.0);
}

/// max over t = 0, 0.05, ..., t_end of ||x_T(t) - x(t)||_inf, sampled vs the continuous exact solution.
double sampled_deviation(const Paper& p, double T, double t_end) {
  const std::vector<double> times = output_times(t_end, 0.05);
  std::vector<VectorXd> ref;
  make_exact_integrator(p.system.A())->integrate(p.system.initial_state(), times,
                                                 [&](std::size_t, double, const Eigen::Ref<const VectorXd>& x) {
                                                   ref.emplace_back(x);
                                                   return true;
                                                 });
  double dev = 0.0;
  make_sampled_integrator(p.Ad(T), T)->integrate(p.system.initial_state(), times,
                                                 [&](std::size_t k, double, const Eigen::Ref<const VectorXd>& x) {
                                                   dev = std::max(dev, (x - ref[k]).lpNorm<Eigen::Infinity>());
                                                   return true;
                                                 });
  return dev;
}

TEST(SampledData, ConvergesToTheContinuousLoopAtFirstOrder) {
  const Paper p;
  const double e1 = sampled_deviation(p, 0.01, 5.0);
  const double e2 = sampled_deviation(p, 0.005, 5.0);
  const double e3 = sampled_deviation(p, 0.0025, 5.0);
  // Forward Euler is first order: halving T halves the deviation (observed order in [0.8, 1.2]:
  // the O(T^2) remainder is a few % at these T).
  EXPECT_NEAR(std::log2(e1 / e2), 1.0, 0.2) << e1 << " " << e2;
  EXPECT_NEAR(std::log2(e2 / e3), 1.0, 0.2) << e2 << " " << e3;
  RecordProperty("deviations", std::to_string(e1) + " " + std::to_string(e2) + " " + std::to_string(e3));
}

TEST(SampledData, SimulateAndAnalyzeCommandsTakeTheSamplePeriod) {
  const auto r = test::run_cli("simulate --sample-period 0.01 --t-end 2");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("sample period: 0.01 s"), std::string::npos) << r.out;
  EXPECT_EQ(test::run_cli("simulate --sample-period 0.03 --t-end 2").exit_code, 2);  // dt = 0.05 not a multiple
  const auto a = test::run_cli("analyze --sample-period 0.01");
  EXPECT_EQ(a.exit_code, 0) << a.err;
  EXPECT_NE(a.out.find("largest stable sample period"), std::string::npos) << a.out;
}

TEST(SampledData, SweepOverTheSamplePeriodFindsTheStabilityLimit) {
  // T_max = 0.0291 s: 0.02 is stable, 0.03 is not (docs/sampled-data.md).
  const auto r = test::run_cli("sweep --param T --from 0.02 --to 0.03 --count 2");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("stable at 1 of 2 points"), std::string::npos) << r.out;
  EXPECT_EQ(test::run_cli("sweep --param T --from 0.01 --to 0.02 --count 2 --simulate").exit_code, 2);
}

}  // namespace
}  // namespace formpursuit
