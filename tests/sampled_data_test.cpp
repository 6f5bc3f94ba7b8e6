// Properties of the sampled-data law (model.md section 9): the ZOH controller, the exact
// one-period transition against a literal sample-by-sample loop, its spectrum, the largest
// stable period, and first-order convergence to the continuous loop as T -> 0; the sparse
// sampled maps and the CVODE sampled integrator (re-initialised at every sample) against the
// exact discrete propagation and against the literal loop on a 5388-state swarm.

#include <gtest/gtest.h>

#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <unistd.h>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/model/exosystem.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/run/simulation.hpp"
#include "formpursuit/ode/integrate.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "loop/held_flow.hpp"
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

/// The sampled loop written out literally, drone by drone, for `steps` periods from x0 (any
/// scenario; sparse A, per-drone exponentials only, so it scales to large swarms).
VectorXd literal_sampled_run(const Scenario& s, const NetworkCertificate& cert, const ClosedLoopSystem& system,
                             double T, int steps, VectorXd x) {
  const StateLayout& L = system.layout();
  const SparseMatrixCSR& A = system.A();
  const MatrixXd Pi = target_Pi(s.target.order);
  const Index nv = L.v0_dim;
  std::vector<DiscreteController> ctrl;
  for (const DroneDesign& d : cert.design.drones) ctrl.push_back(discretise_controller(d, T));
  for (int k = 0; k < steps; ++k) {
    VectorXd next = x;
    const VectorXd f = A * x;  // the continuous right-hand side, for the Euler estimators
    const VectorXd v0 = x.segment(L.v0, nv);
    for (std::size_t i = 0; i < s.drones.size(); ++i) {
      const auto& o = L.drones[i];
      const DroneDesign& d = cert.design.drones[i];
      const Drone& dr = s.drones[i];
      next.segment(o.eta, 3) = x.segment(o.eta, 3) + T * f.segment(o.eta, 3);
      if (o.theta >= 0) next.segment(o.theta, nv) = x.segment(o.theta, nv) + T * f.segment(o.theta, nv);
      const VectorXd h = x.segment(o.h, o.h_dim);
      const VectorXd ehat = o.theta < 0 ? VectorXd(x.segment(o.x, 3) - Pi * v0 - dr.formation.phi * h)
                                        : VectorXd(x.segment(o.eta, 3) - Pi * x.segment(o.theta, nv) - dr.formation.phi * h);
      const DiscreteController& c = ctrl[i];
      next.segment(o.z, o.z_dim) = c.Gc_d * x.segment(o.z, o.z_dim) + c.Gin_d * ehat;
      // The drone under the held u = K z(k): expm of the augmented [[A_i, B u], [0, 0]].
      MatrixXd M = MatrixXd::Zero(7, 7);
      M.topLeftCorner(6, 6) = drone_A(dr.k_nominal + dr.w);
      M.block(0, 6, 6, 1) = drone_B() * (d.K * x.segment(o.z, o.z_dim));
      VectorXd xi(7);
      xi << x.segment(o.x, 6), 1.0;
      next.segment(o.x, 6) = ((M * T).exp() * xi).head(6);
      next.segment(o.h, o.h_dim) = (dr.formation.Phi * T).exp() * h;
    }
    next.segment(L.v0, nv) = (target_Ups(s.target.order) * T).exp() * v0;
    x = next;
  }
  return x;
}

VectorXd literal_sampled_run(const Paper& p, double T, int steps) {
  return literal_sampled_run(p.scenario, p.cert, p.system, T, steps, p.system.initial_state());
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

// On swarm-6 (blind drones on a cycle) the sampled loop is not block triangular: Euler's eta step
// feeds a blind drone's motion back into its ehat_i (docs/sampled-data.md section 3). The
// reported radius must be Ad's own (a direct eigenvalue computation, neutral modes off the unit
// circle dropped as above), not the largest block radius, which is 3e-5 too large at T = 0.01.
TEST(SampledData, RadiusIsTheWholeLoopsNotTheBlocks) {
  const Scenario s = test::load_data_scenario("swarm-6.json");
  const NetworkCertificate cert = certify_network(s);
  const ClosedLoopSystem system(s, cert.graph, cert.design, Coordinates::physical);
  for (double T : {0.001, 0.01}) {
    const Eigen::VectorXcd ev =
        Eigen::EigenSolver<MatrixXd>(sampled_transition(s, cert.graph, cert.design, system, T), false).eigenvalues();
    double rho = 0.0;
    for (Index k = 0; k < ev.size(); ++k)
      if (std::abs(std::abs(ev(k)) - 1.0) > 1e-4) rho = std::max(rho, std::abs(ev(k)));
    const SampledStability st = sampled_stability(s, cert, T);
    EXPECT_TRUE(st.exact);
    // 216 x 216 nonnormal eigenvalues: 1e-8 is well above their rounding, and far below the
    // blocks' error (2.8e-7 at T = 0.001, 3.0e-5 at T = 0.01), which must be there to be seen.
    EXPECT_NEAR(st.spectral_radius, rho, 1e-8) << "T = " << T;
    double blocks = std::max(st.consensus_radius, st.theta_radius);
    for (double r : st.drone_radius) blocks = std::max(blocks, r);
    EXPECT_GT(blocks - rho, 1e-7) << "T = " << T;
    EXPECT_EQ(sampled_stability(s, cert, system, T).spectral_radius, st.spectral_radius);
  }
}

// The radius is taken block by block over the strongly connected components of the deflated
// map, and the map's exponential by the loop's structure: on the paper loop (acyclic graph,
// blocks of one drone's axis) the result is the radius of the whole dense Ad.
TEST(SampledData, BlockRadiusOfTheStructuredTransitionIsTheDenseMapsRadius) {
  const Scenario s = paper_scenario();
  const NetworkCertificate cert = certify_network(s);
  const ClosedLoopSystem system(s, cert.graph, cert.design, Coordinates::physical);
  for (double T : {0.004, 0.01, 0.03}) {
    const MatrixXd dense = sampled_transition(s, cert.graph, cert.design, system, T);
    const MatrixXd structured =
        sampled_transition(s, cert.graph, cert.design, system, T, TransitionExponential::structured);
    // Both are expm of the same generator to rounding (Pade 13 on 144 or on <= 52 states):
    // 1e-13 of the largest entry is a few hundred ulps, far below any eigenvalue effect here.
    EXPECT_LE((dense - structured).cwiseAbs().maxCoeff(), 1e-13 * dense.cwiseAbs().maxCoeff()) << "T = " << T;
    const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(dense, false).eigenvalues();
    double rho = 0.0;
    for (Index k = 0; k < ev.size(); ++k)
      if (std::abs(std::abs(ev(k)) - 1.0) > 1e-4) rho = std::max(rho, std::abs(ev(k)));
    const double blockwise = radius_without_neutral_modes(structured, system.layout(), 0);
    // The dense 144 x 144 nonnormal eigenvalues carry ~1e-12 of rounding; 1e-10 is above it and
    // far below the gaps between the loop's radii (the drones differ by 1e-4).
    EXPECT_NEAR(blockwise, rho, 1e-10) << "T = " << T;
    EXPECT_EQ(sampled_stability(s, cert, system, T).spectral_radius, blockwise);
  }
}

double dense_radius(const MatrixXd& M) { return Eigen::EigenSolver<MatrixXd>(M, false).eigenvalues().cwiseAbs().maxCoeff(); }

// The network radii come from the graph's spectrum; here they are checked against the dense
// maps themselves on swarm-6 (a cycle, complex eigenvalues of L1, target order 2, two seers):
// theta: I + T (I kron Ups - mu_theta L1 kron F Pi); consensus: I - T mu_eta L without the
// neutral eigenvalue 1 (from L's zero eigenvalue).
TEST(SampledData, NetworkRadiiFromTheSpectrumEqualTheDenseMaps) {
  const Scenario s = test::load_data_scenario("swarm-6.json");
  const NetworkCertificate cert = certify_network(s);
  const MatrixXd Ups = target_Ups(s.target.order), Pi = target_Pi(s.target.order);
  const MatrixXd FPi = cert.design.riccati.F * Pi, L1 = MatrixXd(cert.graph.L1), L = MatrixXd(cert.graph.L);
  const Index nb = L1.rows(), d = Ups.rows();
  for (double T : {0.002, 0.01, 0.05}) {
    MatrixXd Th = MatrixXd::Identity(nb * d, nb * d);
    for (Index a = 0; a < nb; ++a) {
      Th.block(a * d, a * d, d, d) += T * Ups;
      for (Index b = 0; b < nb; ++b) Th.block(a * d, b * d, d, d) -= T * s.gains.mu_theta * L1(a, b) * FPi;
    }
    const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(MatrixXd::Identity(L.rows(), L.cols()) -
                                                                 T * s.gains.mu_eta * L, false).eigenvalues();
    double consensus = 0.0;
    for (Index k = 0; k < ev.size(); ++k)
      if (std::abs(ev(k) - 1.0) > 1e-12) consensus = std::max(consensus, std::abs(ev(k)));
    const SampledStability st = sampled_stability(s, cert, T);
    // Both sides are eigenvalues of well-conditioned maps of norm ~1 (the per-axis blocks are
    // exact similarity pieces of the Kronecker map): rounding level, 1e-12.
    EXPECT_NEAR(st.theta_radius, dense_radius(Th), 1e-12) << "T = " << T;
    EXPECT_NEAR(st.consensus_radius, consensus, 1e-12) << "T = " << T;
  }
}

TEST(SampledData, UnresolvablySmallPeriodsAreUsageErrors) {
  const Paper p;
  EXPECT_THROW(sampled_stability(p.scenario, p.cert, 1e-300), UsageError);
  EXPECT_THROW(sampled_stability(p.scenario, p.cert, 0.0), UsageError);
  // At the limit the slowest modes are still resolved: radius 1 - O(1e-10) < 1.
  EXPECT_TRUE(sampled_stability(p.scenario, p.cert, kMinSamplePeriod).stable());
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
  EXPECT_EQ(test::run_cli("simulate --sample-period 0.03 --t-end 2").exit_code, 0);  // dt = 0.05 between samples: allowed
  const auto a = test::run_cli("analyze --sample-period 0.01");
  EXPECT_EQ(a.exit_code, 0) << a.err;
  EXPECT_NE(a.out.find("largest stable sample period"), std::string::npos) << a.out;
}

TEST(SampledData, SweepOverTheSamplePeriodFindsTheStabilityLimit) {
  // T_max = 0.0291 s: 0.02 is stable, 0.03 is not (docs/sampled-data.md).
  const auto r = test::run_cli("sweep --param T --from 0.02 --to 0.03 --count 2");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("stable at 1 of 2 points"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("largest stable sample period: 0.0291"), std::string::npos) << r.out;
  // --simulate needs every T to divide dt = 0.05 s (0.02 does not); see sweep_period_test.cpp.
  EXPECT_EQ(test::run_cli("sweep --param T --from 0.01 --to 0.02 --count 2 --simulate").exit_code, 2);
}


TEST(SampledData, SparseMapsAreTheDenseTransitionsRows) {
  const Paper p;
  const double T = 0.01;
  const MatrixXd Ad = p.Ad(T);
  const SampledLinearSystem sys = sampled_system(p.scenario, p.cert.design, p.system, T);
  const Index n = p.system.dim();
  // 4 drones: eta 4 x 3, theta 3 blind x 6, z 4 x 18.
  ASSERT_EQ(sys.discrete.size(), static_cast<std::size_t>(12 + 18 + 72));
  ASSERT_EQ(sys.update.rows(), static_cast<Index>(sys.discrete.size()));
  std::vector<char> held(static_cast<std::size_t>(n), 0);
  const MatrixXd D(sys.update), H(sys.hold), A(p.system.A());
  for (std::size_t r = 0; r < sys.discrete.size(); ++r) {
    const Index j = sys.discrete[r];
    held[static_cast<std::size_t>(j)] = 1;
    // The same formulas term by term: equal to rounding (entries up to ~1e3 T).
    EXPECT_LT((D.row(static_cast<Index>(r)) - Ad.row(j)).lpNorm<Eigen::Infinity>(), 1e-12) << "state " << j;
    EXPECT_EQ(H.row(j).lpNorm<Eigen::Infinity>(), 0.0) << "held state " << j << " must not move";
  }
  // The continuous rows: H is A there, and expm(H T) gives Ad's continuous rows.
  const MatrixXd E = (H * T).exp();
  for (Index j = 0; j < n; ++j) {
    if (held[static_cast<std::size_t>(j)]) continue;
    EXPECT_EQ((H.row(j) - A.row(j)).lpNorm<Eigen::Infinity>(), 0.0) << "state " << j;
    EXPECT_LT((E.row(j) - Ad.row(j)).lpNorm<Eigen::Infinity>(), 1e-12) << "state " << j;
  }
}

/// The contract's relative error max_k ||x_k - xref_k||_inf / max_k ||xref_k||_inf of the CVODE
/// sampled run against Ad^k x0, at every sample k T up to t_end.
double cvode_vs_exact(const Paper& p, double T, double t_end, const CvodeOptions& c, IntegratorStatistics* stats = nullptr) {
  const std::vector<double> times = output_times(t_end, T);
  const MatrixXd Ad = p.Ad(T);
  VectorXd ref = p.system.initial_state();
  double diff = 0.0, ref_max = 0.0;
  auto integ = make_sampled_cvode_integrator(p.scenario, p.cert.design, p.system, T, c);
  const IntegrationResult r =
      integ->integrate(p.system.initial_state(), times, [&](std::size_t k, double, const Eigen::Ref<const VectorXd>& x) {
        if (k > 0) ref = Ad * ref;  // one period per output: the exact discrete loop
        diff = std::max(diff, (x - ref).lpNorm<Eigen::Infinity>());
        ref_max = std::max(ref_max, ref.lpNorm<Eigen::Infinity>());
        return true;
      });
  EXPECT_EQ(r.outputs, times.size());
  EXPECT_EQ(r.stats.restarts, static_cast<long>(times.size() - 1));  // one CVodeReInit per sample
  if (stats) *stats = r.stats;
  return diff / ref_max;
}

TEST(SampledData, CvodeSampledRunMatchesTheExactDiscretePropagation) {
  const Paper p;
  CvodeOptions c;  // BDF, rtol = atol = 1e-10
  IntegratorStatistics st;
  const double err = cvode_vs_exact(p, 0.01, 10.0, c, &st);
  // Bound: each period is an independent CVODE solve started at order 1 (the held input jumps
  // at the sample), ~25 steps of local error <= rtol |x| + atol; 1000 periods of it accumulate,
  // and the neutral modes (target and formation exosystem, consensus) never damp it, the
  // target's velocity error even integrating into position. Measured 1.1e-8 relative
  // (max |x| = 461); 5e-8 leaves a factor 4 of margin. Any modelling slip (the update applied
  // before the flow, a z row using the new ehat, a missing hold row) is an O(T) = 1e-2 error.
  EXPECT_LT(err, 5e-8);
  EXPECT_EQ(st.restarts, 1000);
  RecordProperty("relative_error_bdf_1e-10", ::testing::PrintToString(err));
  // It is CVODE's tolerance, not a different loop: 100 x tighter gives >= 10 x smaller error
  // (measured 1.7e-10 at 1e-12), with Adams too.
  c.rtol = c.atol = 1e-12;
  const double tight = cvode_vs_exact(p, 0.01, 10.0, c);
  EXPECT_LT(tight, err / 10.0);
  c.rtol = c.atol = 1e-10;
  c.method = IntegrationMethod::adams;
  const double adams = cvode_vs_exact(p, 0.01, 10.0, c);
  EXPECT_LT(adams, 5e-8);
  RecordProperty("relative_error_bdf_1e-12", ::testing::PrintToString(tight));
  RecordProperty("relative_error_adams_1e-10", ::testing::PrintToString(adams));
}

TEST(SampledData, CvodeSampledIntegratorChecksItsInputs) {
  const Paper p;
  auto integ = make_sampled_cvode_integrator(p.scenario, p.cert.design, p.system, 0.01);
  EXPECT_EQ(integ->name(), "sampled-cvode-bdf");
  auto none = [](std::size_t, double, const Eigen::Ref<const VectorXd>&) { return true; };
  EXPECT_NO_THROW(integ->integrate(p.system.initial_state(), {0.0, 0.015}, none));  // between samples: allowed
  // Two outputs within 1e-9 T of the same sample.
  EXPECT_THROW(integ->integrate(p.system.initial_state(), {0.0, 0.02, 0.02 + 1e-13}, none), std::invalid_argument);
  SampledLinearSystem bad = sampled_system(p.scenario, p.cert.design, p.system, 0.01);
  bad.hold = p.system.A();  // the discrete rows would move between samples
  EXPECT_THROW(make_sampled_cvode_integrator(std::move(bad)), std::invalid_argument);
}

// The CVODE sampled path is sparse: on a 30-drone swarm (1080 states) with the dense limit set
// below that (the ASan build is too slow for a swarm beyond the default 3000: 150 drones took
// minutes there), it runs where --method expm is refused, and matches the literal loop.
TEST(SampledData, CvodeSampledPathScalesBeyondTheDenseLimit) {
  GenerateOptions g;
  g.drones = 30;
  g.seers = 3;
  const Scenario s = generate_scenario(g);
  const NetworkCertificate cert = certify_network(s);
  const ClosedLoopSystem system(s, cert.graph, cert.design, Coordinates::physical);
  const Eigen::Index dense_limit = 500;
  ASSERT_GT(system.dim(), dense_limit);  // the integrator itself has no limit
  const double T = 0.01;
  const int steps = 20;
  auto integ = make_sampled_cvode_integrator(s, cert.design, system, T);
  VectorXd end;
  integ->integrate(system.initial_state(), output_times(steps * T, T),
                   [&](std::size_t, double, const Eigen::Ref<const VectorXd>& x) {
                     end = x;
                     return true;
                   });
  const VectorXd ref = literal_sampled_run(s, cert, system, T, steps, system.initial_state());
  // 20 periods of the literal per-drone loop (per-drone expm, no dense n x n): CVODE at
  // rtol 1e-10 accumulates ~25 steps x 20 periods of local error, ~1e-9 relative; 1e-8 bound.
  const double rel = (end - ref).lpNorm<Eigen::Infinity>() / ref.lpNorm<Eigen::Infinity>();
  EXPECT_LT(rel, 1e-8);
  RecordProperty("relative_error_1080_states", ::testing::PrintToString(rel));
  // And simulate() takes it past the dense limit (which only --method expm / --verify have).
  SimulationOptions o;
  o.dense_limit = dense_limit;
  o.auto_sampled_exact_states = dense_limit;
  o.sample_period = T;
  o.t_end = 0.1;
  o.dt = 0.05;
  const SimulationSummary sum = simulate(s, o);
  EXPECT_EQ(sum.integrator, "sampled-cvode-bdf");
  EXPECT_EQ(sum.outputs, 3u);
  EXPECT_EQ(sum.stats.restarts, 10);
  o.method = SimulationMethod::expm;
  EXPECT_THROW(simulate(s, o), UsageError);
}

TEST(SampledData, SimulateVerifiesTheSampledRunAgainstTheExactPropagation) {
  const auto r = test::run_cli("simulate --sample-period 0.01 --t-end 5 --method bdf --verify");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("integrator: sampled-cvode-bdf"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("verify reference: exact sampled propagation"), std::string::npos) << r.out;
  const auto at = r.out.find("verify relative error vs expm: ");
  ASSERT_NE(at, std::string::npos) << r.out;
  const double rel = std::stod(r.out.substr(at + 31));
  EXPECT_LT(rel, 5e-8);
  EXPECT_GT(rel, 0.0);  // a different integrator: not bit-identical to Ad^k
  const auto e = test::run_cli("simulate --sample-period 0.01 --t-end 1 --method expm --verify");
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_NE(e.out.find("integrator: sampled-exact"), std::string::npos) << e.out;
  EXPECT_NE(e.out.find("verify relative error vs expm: 0 "), std::string::npos) << e.out;
}

// ---------------------------------------------------------------------------------------
// Outputs between samples (any --dt, --t-end): the plant runs on under the held input.

/// Every row of a run, in output order.
std::vector<VectorXd> rows_of(Integrator& integrator, const VectorXd& x0, const std::vector<double>& times) {
  std::vector<VectorXd> rows;
  const IntegrationResult r = integrator.integrate(x0, times, [&](std::size_t k, double, const Eigen::Ref<const VectorXd>& x) {
    EXPECT_EQ(k, rows.size());
    rows.emplace_back(x);
    return true;
  });
  EXPECT_EQ(r.outputs, times.size());
  return rows;
}

// The held flow by H's structure is the dense expm(H tau) x (Eigen's scaling and squaring on
// the whole loop) to rounding: 1e-13 of the state (the structured propagator's bound against
// the dense exponential, docs/performance.md section 11); the held states are the sample's bit
// for bit (their rows of H are zero: exact sources, expm(0) = 1). One exponential per distinct
// tau; a cache bounded to one tau recomputes on every change and stays exact.
TEST(SampledData, HeldFlowIsTheDenseExponentialOfTheHoldGenerator) {
  const Paper p;
  const double T = 0.01;
  const MatrixXd H = sampled_hold_generator(p.system);
  const VectorXd x = p.Ad(T) * p.system.initial_state();
  const std::vector<double> taus{0.0037, 0.0074, 0.0037, 0.0011, 0.0037 + 1e-16};
  for (const double budget : {256e6, 1.0}) {
    detail::HeldFlow flow(H, T, budget);
    IntegratorStatistics stats;
    VectorXd out(x.size());
    for (double tau : taus) {
      flow.apply(tau, x, out, stats);
      const VectorXd want = (H * tau).exp() * x;
      EXPECT_LT((out - want).lpNorm<Eigen::Infinity>(), 1e-13 * want.lpNorm<Eigen::Infinity>()) << tau;
      for (Index r = 0; r < H.rows(); ++r)
        if (H.row(r).isZero(0.0)) {
          EXPECT_EQ(out(r), x(r)) << r;
        }
      EXPECT_LE(flow.cached_taus(), budget == 1.0 ? 1u : 3u);
    }
    // 3 distinct taus (the last is the first's within 1e-12 T); a one-tau cache holds only the
    // previous tau, and every tau differs from its predecessor: 5 computations.
    EXPECT_EQ(stats.expm_evaluations, budget == 1.0 ? 5L : 3L);
    flow.clear();
    EXPECT_EQ(flow.cached_taus(), 0u);
  }
}

std::unique_ptr<Integrator> exact_sampled(const Paper& p, double T) {
  return make_sampled_integrator(p.Ad(T), sampled_hold_generator(p.system), T);
}

TEST(SampledData, HalfPeriodOutputsKeepTheSampleRowsBitForBit) {
  const Paper p;
  const double T = 0.01;
  const std::vector<double> full = output_times(1.0, T);
  for (const std::size_t m : {2u, 4u, 8u}) {  // dt = T / m; with m = 8 steps often pass outputs and the sample
  const std::vector<double> half = output_times(1.0, T / static_cast<double>(m));
  ASSERT_EQ(half.size(), m * (full.size() - 1) + 1);
  for (std::size_t k = 0; k < full.size(); ++k) ASSERT_EQ(half[m * k], full[k]);  // mk (T/m) == k T exactly (m a power of 2)
  const VectorXd x0 = p.system.initial_state();
  // Exact: the sample rows are the same products Ad^k x0; CVODE: the same steps to every
  // sample (one-step mode towards tb sizes and cuts its steps as the normal mode does, the
  // midpoints read off the interpolant without touching CVODE's history).
  auto cvode = [&] { return make_sampled_cvode_integrator(p.scenario, p.cert.design, p.system, T); };
  for (int path = 0; path < 2; ++path) {
    const auto a = path == 0 ? rows_of(*exact_sampled(p, T), x0, full) : rows_of(*cvode(), x0, full);
    const auto b = path == 0 ? rows_of(*exact_sampled(p, T), x0, half) : rows_of(*cvode(), x0, half);
    ASSERT_EQ(b.size(), half.size());
    for (std::size_t k = 0; k < a.size(); ++k) ASSERT_TRUE(a[k] == b[m * k]) << "path " << path << " m " << m << " sample " << k;
    // The old two-argument exact integrator (no hold generator) gives the same sample rows.
    if (path == 0) {
      EXPECT_TRUE(rows_of(*make_sampled_integrator(p.Ad(T), T), x0, full) == a);
    }
  }
  EXPECT_THROW(rows_of(*make_sampled_integrator(p.Ad(T), T), x0, half), std::invalid_argument);
  }
}

TEST(SampledData, RowsBetweenSamplesAreTheHeldFlowOfTheContinuousPart) {
  const Paper p;
  const double T = 0.01;
  const StateLayout& L = p.system.layout();
  // The discrete states (held between samples) and the continuous ones, from the layout.
  std::vector<char> held(static_cast<std::size_t>(L.dim), 0);
  for (const auto& o : L.drones) {
    for (Index j = 0; j < 3; ++j) held[static_cast<std::size_t>(o.eta + j)] = 1;
    if (o.theta >= 0)
      for (Index j = 0; j < L.v0_dim; ++j) held[static_cast<std::size_t>(o.theta + j)] = 1;
    for (Index j = 0; j < o.z_dim; ++j) held[static_cast<std::size_t>(o.z + j)] = 1;
  }
  std::vector<Index> c, d;
  for (Index j = 0; j < L.dim; ++j) (held[static_cast<std::size_t>(j)] ? d : c).push_back(j);
  const MatrixXd A = MatrixXd(p.system.A());
  const Index nc = static_cast<Index>(c.size()), nd = static_cast<Index>(d.size());
  // x_c(kT + tau) = expm(A_cc tau) x_c(kT) + int_0^tau expm(A_cc s) ds A_cd x_d(kT), x_d held:
  // read off the augmented exponential expm([[A_cc, A_cd], [0, 0]] tau).
  MatrixXd M = MatrixXd::Zero(nc + nd, nc + nd);
  for (Index r = 0; r < nc; ++r) {
    for (Index q = 0; q < nc; ++q) M(r, q) = A(c[r], c[q]);
    for (Index q = 0; q < nd; ++q) M(r, nc + q) = A(c[r], d[q]);
  }
  // Outputs every 0.0037 s to 0.2 s (neither a multiple of T): tau takes 54 distinct values
  // (one dense reference exponential each: the horizon is kept short for the sanitized build).
  const std::vector<double> times = output_times(0.2, 0.0037);
  ASSERT_NE(times.back(), times[times.size() - 2] + 0.0037);  // t_end = 0.2 appended off the grid
  const VectorXd x0 = p.system.initial_state();
  const auto rows = rows_of(*exact_sampled(p, T), x0, times);
  const auto samples = rows_of(*exact_sampled(p, T), x0, output_times(0.2, T));
  double worst = 0.0, scale = 0.0;
  int between = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const long n = static_cast<long>(std::floor(times[k] / T + 1e-9));
    const double tau = times[k] - static_cast<double>(n) * T;
    const VectorXd& s = samples[static_cast<std::size_t>(n)];
    VectorXd want = s;
    if (tau > 1e-9 * T) {
      ++between;
      VectorXd xa(nc + nd);
      for (Index r = 0; r < nc; ++r) xa(r) = s(c[r]);
      for (Index r = 0; r < nd; ++r) xa(nc + r) = s(d[r]);
      const VectorXd ya = (M * tau).exp() * xa;
      for (Index r = 0; r < nc; ++r) want(c[r]) = ya(r);
    }
    worst = std::max(worst, (rows[k] - want).lpNorm<Eigen::Infinity>());
    scale = std::max(scale, want.lpNorm<Eigen::Infinity>());
    for (Index r = 0; r < nd; ++r) ASSERT_EQ(rows[k](d[r]), s(d[r])) << "held state moved at t = " << times[k];
  }
  EXPECT_GT(between, 50);
  // Pade-13 exponentials of the same flow (the integrator's per block of H, the reference's of
  // the whole continuous part; norm * tau < 1, no squaring) applied to a state of norm
  // `scale`: they differ by rounding, a few hundred ulp of the state at most.
  EXPECT_LT(worst, 1e-12 * scale) << worst << " of " << scale;
  std::ostringstream m;
  m << worst / scale;
  RecordProperty("held_flow_error", m.str());
}

TEST(SampledData, CvodeAgreesWithTheExactPathBetweenSamples) {
  const Paper p;
  const double T = 0.01;
  const std::vector<double> times = output_times(2.0, 0.0037);  // t_end = 2 off the grid too
  const VectorXd x0 = p.system.initial_state();
  const auto exact = rows_of(*exact_sampled(p, T), x0, times);
  const auto cv = rows_of(*make_sampled_cvode_integrator(p.scenario, p.cert.design, p.system, T), x0, times);
  double worst = 0.0, scale = 0.0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    worst = std::max(worst, (cv[k] - exact[k]).lpNorm<Eigen::Infinity>());
    scale = std::max(scale, exact[k].lpNorm<Eigen::Infinity>());
  }
  // CVODE at rtol = atol = 1e-10 per period (200 periods), its interpolant between steps of
  // the same order: the bound of the sampled --verify test below (5e-8 relative).
  EXPECT_LT(worst, 5e-8 * scale) << worst << " of " << scale;
  EXPECT_GT(worst, 0.0);
  std::ostringstream m;
  m << worst / scale;
  RecordProperty("cvode_vs_exact", m.str());
  // Stopping early inside a period.
  std::size_t seen = 0;
  make_sampled_cvode_integrator(p.scenario, p.cert.design, p.system, T)
      ->integrate(x0, times, [&](std::size_t k, double, const Eigen::Ref<const VectorXd>&) { seen = k + 1; return k < 5; });
  EXPECT_EQ(seen, 6u);
}

TEST(SampledData, SimulateAcceptsAnyOutputStepAndKeepsTheSampleRows) {
  const auto dir = std::filesystem::temp_directory_path() / ("fp-sampled-dt-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string a = (dir / "T.csv").string(), b = (dir / "half.csv").string();
  for (const char* method : {"expm", "bdf"}) {
    const std::string common = std::string("simulate --sample-period 0.01 --t-end 1 --method ") + method;
    const auto ra = test::run_cli(common + " --dt 0.01 --out " + a);
    const auto rb = test::run_cli(common + " --dt 0.005 --out " + b);
    ASSERT_EQ(ra.exit_code, 0) << ra.err;
    ASSERT_EQ(rb.exit_code, 0) << rb.err;
    std::istringstream sa(test::slurp(a)), sb(test::slurp(b));
    std::vector<std::string> la, lb;
    for (std::string l; std::getline(sa, l);) la.push_back(l);
    for (std::string l; std::getline(sb, l);) lb.push_back(l);
    ASSERT_EQ(la.size(), 102u);  // header + 101 rows
    ASSERT_EQ(lb.size(), 202u);
    EXPECT_EQ(la[0], lb[0]);
    for (std::size_t k = 1; k < la.size(); ++k) ASSERT_EQ(la[k], lb[2 * k - 1]) << method << " row " << k;
  }
  // Neither dt nor t_end a multiple of T (both refused before).
  const auto r = test::run_cli("simulate --sample-period 0.01 --dt 0.0137 --t-end 1.003 --verify");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("verify relative error vs expm: 0 "), std::string::npos) << r.out;  // sampled-exact both
  const auto v = test::run_cli("simulate --sample-period 0.01 --dt 0.0137 --t-end 1.003 --method bdf --verify");
  ASSERT_EQ(v.exit_code, 0) << v.err;
  const auto at = v.out.find("verify relative error vs expm: ");
  ASSERT_NE(at, std::string::npos) << v.out;
  EXPECT_LT(std::stod(v.out.substr(at + 31)), 5e-8);  // as SimulateVerifiesTheSampledRun... below
  std::filesystem::remove_all(dir);
}

// --method auto: the dense exact transition below SimulationOptions::auto_sampled_exact_states
// (the paper's 144 states), CVODE re-initialised at every sample above (the 5388-state swarm
// of the test above takes CVODE the same way).
TEST(SampledData, AutoTakesTheExactTransitionForSmallSystems) {
  SimulationOptions o;
  o.sample_period = 0.01;
  o.t_end = 1.0;
  EXPECT_EQ(simulate(paper_scenario(), o).integrator, "sampled-exact");
  o.auto_sampled_exact_states = 100;
  EXPECT_EQ(simulate(paper_scenario(), o).integrator, "sampled-cvode-bdf");
}

}  // namespace
}  // namespace formpursuit
