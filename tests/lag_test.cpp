// Inner-loop lag (model.md section 12, issue 14 item 2): the scenario fields and --tau, tau = 0
// bit for bit, the lagged loop in both coordinate systems against the dense exponential of the
// assembled loop, the sampled law, tau_max from the pencil and W_i(tau), the refusals.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "formpursuit/batch/montecarlo.hpp"
#include "formpursuit/batch/sweep.hpp"
#include "formpursuit/certify/lag.hpp"
#include "formpursuit/certify/robustness.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/design/closed_loop.hpp"
#include "formpursuit/design/lag.hpp"
#include "formpursuit/io/report.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "formpursuit/loop/saturation.hpp"
#include "formpursuit/model/lag.hpp"
#include "formpursuit/numerics/spectral.hpp"
#include "formpursuit/run/analysis.hpp"
#include "formpursuit/run/output_sink.hpp"
#include "formpursuit/run/simulate_request.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

/// The paper scenario with extra top-level JSON text (", \"inner_loop\": {...}") appended.
Scenario paper_with(const std::string& extra) {
  std::string text = std::string(embedded_paper_scenario());
  const auto pos = text.rfind('}');
  return parse_scenario(text.substr(0, pos) + extra + "}");
}

/// The paper scenario with every drone's tau.
Scenario paper_lag(double tau) { return with_lag(paper_scenario(), tau); }

std::string csv_and_summary(const Scenario& scenario, SimulationOptions o, const std::string& name) {
  const test::TempFile csv(name);
  o.csv_path = csv.path();
  std::ostringstream summary;
  SimulationSummary s = simulate(scenario, o);
  s.wall_seconds = s.integration_seconds = 0.0;  // the only run-to-run differences
  print_summary(summary, s);
  std::string text = summary.str();
  // The timing line differs from run to run and the csv line names the file; everything else
  // must be identical.
  std::string kept;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);)
    if (line.find("wall") == std::string::npos && line.rfind("csv: ", 0) != 0) kept += line + "\n";
  return test::slurp(csv.path()) + "\n---\n" + kept;
}

TEST(Lag, ScenarioFieldsAndRanges) {
  const Scenario s = paper_with(", \"inner_loop\": {\"tau\": 0.05}");
  EXPECT_EQ(s.inner_loop.tau, 0.05);
  EXPECT_EQ(drone_lags(s), std::vector<double>(4, 0.05));
  EXPECT_TRUE(any_lag(s));
  EXPECT_FALSE(any_lag(paper_scenario()));
  // A drone's own tau overrides the block.
  std::string text = std::string(embedded_paper_scenario());
  const auto id2 = text.find("\"id\": 2,");
  ASSERT_NE(id2, std::string::npos);
  text.insert(id2, "\"tau\": 0.02, ");
  const Scenario own = parse_scenario(text);
  EXPECT_EQ(drone_lags(own), (std::vector<double>{0.0, 0.02, 0.0, 0.0}));
  EXPECT_EQ(drone_lags(with_lag(own, 0.1)), std::vector<double>(4, 0.1));
  EXPECT_EQ(drone_lags(with_lag(own, std::nullopt)), drone_lags(own));
  // Errors name the JSON path.
  const auto refused = [](const std::string& extra, const std::string& path) {
    try {
      paper_with(extra);
      ADD_FAILURE() << "accepted " << extra;
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  refused(", \"inner_loop\": {\"tau\": -0.01}", "inner_loop.tau");
  refused(", \"inner_loop\": {\"tau\": \"inf\"}", "inner_loop.tau");
  refused(", \"inner_loop\": {\"lag\": 0.1}", "inner_loop");
  std::string bad = std::string(embedded_paper_scenario());
  bad.insert(bad.find("\"id\": 3,"), "\"tau\": -1, ");
  try {
    parse_scenario(bad);
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("drones[2] (id 3).tau"), std::string::npos) << e.what();
  }
  // The option: the same range table, exit 2.
  SimulateRequest r;
  r.tau = -1.0;
  EXPECT_THROW(simulation_options(paper_scenario(), r), UsageError);
  r.tau = 0.05;
  EXPECT_EQ(simulation_options(paper_scenario(), r).tau, 0.05);
}

// tau = 0 (absent, 0 in the file, --tau 0) is today's loop bit for bit: CSV and summary.
TEST(Lag, ZeroLagIsTheLagFreeLoopBitForBit) {
  const Scenario plain = paper_scenario();
  SimulationOptions o = SimulationOptions::from_settings(plain.simulation);
  o.t_end = 3.0;
  for (const char* method : {"auto", "bdf"}) {
    SimulateRequest r;
    r.t_end = 3.0;
    r.method = method;
    const SimulationOptions base = simulation_options(plain, r);
    const std::string reference = csv_and_summary(plain, base, "lag0-ref.csv");
    EXPECT_EQ(csv_and_summary(paper_with(", \"inner_loop\": {\"tau\": 0}"), base, "lag0-file.csv"), reference) << method;
    r.tau = 0.0;
    EXPECT_EQ(csv_and_summary(paper_lag(0.05), simulation_options(plain, r), "lag0-opt.csv"), reference) << method;
  }
  // The sampled law too.
  SimulationOptions so = o;
  so.sample_period = 0.01;
  const std::string sampled = csv_and_summary(plain, so, "lag0-sampled.csv");
  so.tau = 0.0;
  EXPECT_EQ(csv_and_summary(paper_lag(0.05), so, "lag0-sampled-opt.csv"), sampled);
}

TEST(Lag, AbarWithLagStructureAndSmallLagLimit) {
  const Scenario paper = paper_scenario();
  const NetworkCertificate cert = certify_network(paper);
  const Drone& d = paper.drones[1];  // a reference into a named scenario, not a temporary
  const DroneDesign& dd = cert.design.drones[1];
  const double tau = 0.05;
  const MatrixXd A = Abar_c_lag(dd, d.k_nominal, d.w, tau);
  const Index n = 12 + 3 * dd.imodel.m;
  ASSERT_EQ(A.rows(), n + 3);
  // Affine in 1/tau and in w.
  const MatrixXd N = A - lag_inverse_tau_term(dd) / tau;
  EXPECT_LT((Abar_c_lag(dd, d.k_nominal, d.w, 0.2) - N - lag_inverse_tau_term(dd) / 0.2).norm(), 1e-12);
  EXPECT_LT((Abar_c_lag(dd, d.k_nominal, d.w + 1.0, tau) - A - Abar_c_lag_derivative(dd, tau)).norm(), 1e-12);
  EXPECT_EQ((Abar_c_lag(dd, d.k_nominal, d.w, 0.0) - Abar_c(dd, d.k_nominal, d.w)).norm(), 0.0);
  // tau -> 0: the slow spectrum tends to sigma(Abar_ci(w)) (the error is O(tau): 1e-6 s gives
  // ~1e-5 relative, far below the eigenvalue spacing).
  auto slow = sorted_eigenvalues(Abar_c(dd, d.k_nominal, d.w));
  auto lagged = sorted_eigenvalues(Abar_c_lag(dd, d.k_nominal, d.w, 1e-6));
  for (const auto& l : slow) EXPECT_LT(test::distance_to_spectrum(l, lagged), 1e-4 * std::max(1.0, std::abs(l))) << l;
}

// The lagged loop, physical and error coordinates, against the dense exponential of its
// assembled A (CVODE at rtol 1e-10: the contract's relative error below 1e-8), and the two
// coordinate systems against each other.
TEST(Lag, LoopAgainstTheDenseExponential) {
  const Scenario s = paper_lag(0.05);
  const NetworkCertificate cert = certify_network(s);
  const ClosedLoopSystem phys(s, cert.graph, cert.design, Coordinates::physical);
  EXPECT_EQ(phys.dim(), 144 + 12);
  const ClosedLoopSystem err(s, cert.graph, cert.design, Coordinates::error);
  EXPECT_EQ(err.dim(), 126 + 12);
  for (const auto& o : phys.layout().drones) EXPECT_GE(o.a, 0);
  for (Coordinates c : {Coordinates::physical, Coordinates::error}) {
    SimulationOptions o = SimulationOptions::from_settings(s.simulation);
    o.t_end = 10.0;
    o.dt = 0.5;
    o.rtol = 1e-10;
    o.atol = 1e-10;
    o.method = SimulationMethod::bdf;
    o.coords = c;
    o.verify = true;
    const SimulationSummary sum = simulate(s, o);
    ASSERT_TRUE(sum.verification.has_value());
    EXPECT_LT(sum.verification->relative_error, 1e-8) << to_string(c);
    if (c == Coordinates::error) {
      ASSERT_TRUE(sum.verification->max_abs_e_vs_physical_run.has_value());
      // Both runs are CVODE at rtol 1e-10 of states of size ~1e3 m: 1e-5 m is ~1e-8 relative.
      EXPECT_LT(*sum.verification->max_abs_e_vs_physical_run, 1e-5);
    }
  }
  // The error coordinates map exactly: the physical x(0) through to_error and back.
  const VectorXd x0 = phys.initial_physical_state();
  const VectorXd back = err.error_map().to_physical(err.error_map().to_error(x0), 0.0);
  EXPECT_LT((back - x0).lpNorm<Eigen::Infinity>(), 1e-9 * std::max(1.0, x0.lpNorm<Eigen::Infinity>()));
  // And the error flow is the physical flow: xi(t) = to_error(x(t)) at t = 2 s.
  const MatrixXd Ap(phys.A()), Ae(err.A());
  const VectorXd xt = (Ap * 2.0).exp() * x0;
  const VectorXd xi = (Ae * 2.0).exp() * err.initial_state();
  const VectorXd diff = err.error_map().to_error(xt) - xi;
  EXPECT_LT(diff.lpNorm<Eigen::Infinity>(), 1e-7 * std::max(1.0, xt.lpNorm<Eigen::Infinity>()));
}

// One drone, one axis in closed form: with z held constant (the controller states frozen, as
// between two samples of the sampled law), a' = (u - a)/tau from a(0) = 0 is
// a(t) = u (1 - exp(-t/tau)). The sampled law's hold generator propagates exactly that.
TEST(Lag, SampledHoldFeedsTheLagInClosedForm) {
  const Scenario s = paper_lag(0.05);
  const NetworkCertificate cert = certify_network(s);
  const ClosedLoopSystem phys(s, cert.graph, cert.design, Coordinates::physical);
  const MatrixXd H = sampled_hold_generator(phys);
  const VectorXd x0 = phys.initial_physical_state();
  const double t = 0.01;
  const VectorXd xt = (H * t).exp() * x0;
  const VectorXd u = phys.physical_outputs().u * x0;  // K_i z_i(0), held
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    const Index a = phys.layout().drones[i].a;
    for (Index k = 0; k < 3; ++k) {
      const double expected = u(static_cast<Index>(3 * i) + k) * (1.0 - std::exp(-t / 0.05));
      EXPECT_NEAR(xt(a + k), expected, 1e-12 * std::max(1.0, std::abs(expected)));
    }
  }
}

// The sampled law with a lag: the exact transition against CVODE re-initialised at every
// sample, and the per-drone sampled radius against the continuous abscissa for a short T
// (rho = exp(T alpha) + O(T^2)).
TEST(Lag, SampledLawWithLag) {
  const Scenario s = paper_lag(0.05);
  SimulationOptions o = SimulationOptions::from_settings(s.simulation);
  o.t_end = 5.0;
  o.sample_period = 0.01;
  o.method = SimulationMethod::bdf;
  o.verify = true;
  const SimulationSummary sum = simulate(s, o);
  ASSERT_TRUE(sum.verification.has_value());
  // CVODE restarted at each of the 500 samples (rtol 1e-10) accumulates its local errors:
  // measured 3-7e-9 over 5-10 s; 5e-8 leaves a factor ~7.
  EXPECT_LT(sum.verification->relative_error, 5e-8);
  const NetworkCertificate cert = certify_network(s);
  const double T = 1e-4;
  const SampledStability st = sampled_stability(s, cert, T);
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    const double rate = std::log(st.drone_radius[i]) / T;
    // |rate - alpha| = O(T |lambda|^2) for the fastest modes (|lambda| ~ 20 / tau-ish): 1e-2 relative.
    EXPECT_NEAR(rate, cert.drones[i].abscissa, 1e-2 * std::abs(cert.drones[i].abscissa)) << i;
  }
}

// tau_max: Abar_ci(w_i, tau) Hurwitz just below it and not just above it; W_i(tau) -> W_i as
// tau -> 0; the certificate's eigenvalues are eigenvalues of the assembled error loop's A.
TEST(Lag, TauMaxFromThePencil) {
  const Scenario s = paper_lag(0.05);
  const NetworkCertificate cert = certify_network(s);
  const std::vector<DroneLag> lag = certify_lag(s, cert);
  ASSERT_EQ(lag.size(), 4u);
  for (std::size_t i = 0; i < lag.size(); ++i) {
    const Drone& d = s.drones[i];
    const DroneDesign& dd = cert.design.drones[i];
    ASSERT_FALSE(lag[i].margin.unbounded()) << i;
    const double tm = lag[i].margin.tau_max;
    ASSERT_GT(tm, 0.0);
    EXPECT_TRUE(is_hurwitz(matrix_abscissa(Abar_c_lag(dd, d.k_nominal, d.w, 0.999 * tm)))) << i << " " << tm;
    EXPECT_FALSE(is_hurwitz(matrix_abscissa(Abar_c_lag(dd, d.k_nominal, d.w, 1.001 * tm)))) << i << " " << tm;
    // Every smaller lag is Hurwitz (a grid over (0, tau_max)).
    for (double f : {1e-4, 0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99})
      EXPECT_TRUE(is_hurwitz(matrix_abscissa(Abar_c_lag(dd, d.k_nominal, d.w, f * tm)))) << i << " " << f;
    // W_i(tau) -> W_i as tau -> 0: the endpoints move by O(tau).
    const RobustnessSet W = robustness_set(drone_abscissa_evaluator(dd, d.k_nominal));
    const RobustnessSet Wt = robustness_set(drone_abscissa_evaluator(dd, d.k_nominal, 1e-7));
    ASSERT_EQ(W.intervals.size(), Wt.intervals.size()) << i;
    for (std::size_t k = 0; k < W.intervals.size(); ++k) {
      EXPECT_NEAR(Wt.intervals[k].lo, W.intervals[k].lo, 1e-4 * (1.0 + std::abs(W.intervals[k].lo))) << i;
      EXPECT_NEAR(Wt.intervals[k].hi, W.intervals[k].hi, 1e-4 * (1.0 + std::abs(W.intervals[k].hi))) << i;
    }
    // W_i(tau) at the scenario's tau contains w_i exactly when Abar_ci(w_i, tau) is Hurwitz.
    EXPECT_EQ(lag[i].set.contains(d.w), cert.drones[i].robust()) << i;
  }
  // The certificate with lag is the assembled loop's: every eigenvalue of Abar_ci(w_i, tau_i)
  // is an eigenvalue of the error-coordinate A (block triangular: its spectrum is the union).
  const ClosedLoopSystem err(s, cert.graph, cert.design, Coordinates::error);
  const auto all = sorted_eigenvalues(MatrixXd(err.A()));
  for (const auto& dc : cert.drones)
    for (const auto& l : dc.eigenvalues)
      // Repeated eigenvalues (three identical axes) are defective-free but clustered: 1e-6 relative.
      EXPECT_LT(test::distance_to_spectrum(l, all), 1e-6 * std::max(1.0, std::abs(l))) << l;
}

TEST(Lag, AnalyzeReportAndRefusals) {
  const Scenario s = paper_lag(0.05);
  const Analysis a = analyze(s);
  ASSERT_EQ(a.lag.size(), 4u);
  const nlohmann::json j = report_json(s, a);
  ASSERT_TRUE(j.contains("lag"));
  EXPECT_EQ(j["lag"]["drones"].size(), 4u);
  EXPECT_TRUE(j["lag"]["drones"][0]["tau_max"].is_number());
  EXPECT_EQ(j["lag"]["drones"][0]["tau"].get<double>(), 0.05);
  std::ostringstream text;
  write_report_text(text, s, a);
  EXPECT_NE(text.str().find("Inner-loop lag (model.md section 12)"), std::string::npos);
  EXPECT_NE(text.str().find("Abar_ci(w_i, tau_i) Hurwitz"), std::string::npos);
  // Without a lag: no lag section, no key.
  const Analysis plain = analyze(paper_scenario());
  EXPECT_TRUE(plain.lag.empty());
  EXPECT_FALSE(report_json(paper_scenario(), plain).contains("lag"));

  SimulationOptions o = SimulationOptions::from_settings(s.simulation);
  o.t_end = 1.0;
  o.controller = Controller::feedforward;
  EXPECT_THROW(prepare_simulation(s, o), UsageError);

  const test::CommandResult neg = test::run_cli("simulate --tau -0.1 --t-end 1");
  EXPECT_EQ(neg.exit_code, 2) << neg.err;
  const test::CommandResult ok = test::run_cli("simulate --tau 0.05 --t-end 2");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("inner-loop lag: tau 0.05 s"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("(156 states)"), std::string::npos) << ok.out;
  const test::CommandResult off = test::run_cli("simulate --tau 0 --t-end 2");
  EXPECT_EQ(off.exit_code, 0) << off.err;
  EXPECT_EQ(off.out.find("inner-loop lag"), std::string::npos) << off.out;
}

// Saturation with a lag: the lag's input is sat(u), i.e. the channel's input column is the a
// row scaled by 1/tau; a limit far above every input gives the unsaturated lagged run.
TEST(Lag, SaturationFeedsTheLag) {
  const Scenario s = paper_lag(0.05);
  const NetworkCertificate cert = certify_network(s);
  const ClosedLoopSystem phys(s, cert.graph, cert.design, Coordinates::physical);
  const auto channels = saturation_channels(phys, cert.design, std::vector<double>(4, 50.0), AntiWindup::none);
  ASSERT_EQ(channels.size(), 12u);
  for (std::size_t c = 0; c < channels.size(); ++c) {
    ASSERT_EQ(channels[c].input.size(), 1u);
    EXPECT_EQ(channels[c].input[0].first, phys.layout().drones[c / 3].a + static_cast<Index>(c % 3));
    EXPECT_DOUBLE_EQ(channels[c].input[0].second, 1.0 / 0.05);
  }
  SimulationOptions o = SimulationOptions::from_settings(s.simulation);
  o.t_end = 5.0;
  o.method = SimulationMethod::bdf;
  const SimulationSummary free_run = simulate(s, o);
  o.u_max = 1e9;  // never reached: the same linear loop through the saturated integrator
  const SimulationSummary high = simulate(s, o);
  EXPECT_EQ(high.metrics.saturated_fraction, 0.0);
  EXPECT_NEAR(high.final_error, free_run.final_error, 1e-6 * std::max(1.0, free_run.final_error));
  o.u_max = 50.0;
  const SimulationSummary clipped = simulate(s, o);
  EXPECT_GT(clipped.metrics.saturated_fraction, 0.0);
}

// sweep --param tau and montecarlo --tau-dist: a point's drone abscissae are those of
// Abar_ci(w_i, tau), the certificate's for the scenario with that lag.
TEST(Lag, SweepAndMonteCarloOverTau) {
  const Scenario plain = paper_scenario();
  const NetworkCertificate lagged = certify_network(paper_lag(0.05));
  const NetworkCertificate free_cert = certify_network(plain);
  SweepSpec spec;
  spec.param = "tau";
  spec.values = {0.0, 0.05};
  const SweepEvaluator ev(plain, spec);
  const SweepPoint p0 = ev.evaluate(0), p1 = ev.evaluate(1);
  for (std::size_t i = 0; i < plain.drones.size(); ++i) {
    // The same eigenvalues by two routes (Hessenberg QR of the axis blocks, the full matrix):
    // equal to rounding, 1e-9 relative.
    EXPECT_NEAR(p0.drone_abscissa[i], free_cert.drones[i].abscissa, 1e-9 * std::abs(free_cert.drones[i].abscissa));
    EXPECT_NEAR(p1.drone_abscissa[i], lagged.drones[i].abscissa, 1e-9 * std::abs(lagged.drones[i].abscissa));
  }
  EXPECT_NEAR(p1.network_abscissa, lagged.network_abscissa, 1e-9 * std::abs(lagged.network_abscissa));
  spec.values = {-0.1};
  EXPECT_THROW(SweepEvaluator(plain, spec), UsageError);

  MonteCarloSpec mc;
  mc.tau = Distribution::parse("fixed:0.05", "--tau-dist");
  const MonteCarloEvaluator mev(plain, mc);
  EXPECT_NE(mev.header().find(",tau\n"), std::string::npos) << mev.header();
  const SampleResult r = mev.evaluate(3);
  ASSERT_TRUE(r.parameters.tau.has_value());
  EXPECT_EQ(*r.parameters.tau, 0.05);
  for (std::size_t i = 0; i < plain.drones.size(); ++i)
    EXPECT_NEAR(r.abscissa.drones[i], lagged.drones[i].abscissa, 1e-9 * std::abs(lagged.drones[i].abscissa));
  // A uniform lag is drawn from its own stream: inside its range, and different per sample.
  mc.tau = Distribution::parse("uniform:0:0.1", "--tau-dist");
  const MonteCarloEvaluator uev(plain, mc);
  const double t0 = *uev.parameters(0).tau, t1 = *uev.parameters(1).tau;
  EXPECT_NE(t0, t1);
  EXPECT_GE(t0, 0.0);
  EXPECT_LE(t0, 0.1);
  // The w draws do not move when a lag is drawn too (separate streams).
  MonteCarloSpec w_only;
  w_only.w = Distribution::parse("uniform:-1:2", "--w-dist");
  MonteCarloSpec w_tau = w_only;
  w_tau.tau = mc.tau;
  EXPECT_EQ(MonteCarloEvaluator(plain, w_only).parameters(7).w, MonteCarloEvaluator(plain, w_tau).parameters(7).w);
  mc.tau = Distribution::parse("normal:0.05:0.01", "--tau-dist");
  EXPECT_THROW(MonteCarloEvaluator(plain, mc), UsageError);
  mc.tau = Distribution::parse("fixed:-1", "--tau-dist");
  EXPECT_THROW(MonteCarloEvaluator(plain, mc), UsageError);
}

}  // namespace
}  // namespace formpursuit
