// Actuator limits in the sampled-data law together with sensor noise and lossy links, and the
// sampled observer anti-windup (model.md section 12; loop/sampled_saturation.hpp,
// loop/unreliable_links.hpp): u_max = inf and a never-binding limit are the unlimited noisy run
// bit for bit, the exact clipped propagator against the CVODE sampled saturated integrator, one
// clipped sample by hand, the anti-windup's bound on the windup and its T -> 0 limit.

#include <gtest/gtest.h>

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "formpursuit/loop/sampled_saturation.hpp"
#include "formpursuit/loop/saturation.hpp"
#include "formpursuit/loop/unreliable_links.hpp"
#include "formpursuit/model/ranges.hpp"
#include "formpursuit/run/output_sink.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

/// The paper scenario's sampled law with noise (0.1 m, 0.05 m/s: the HIL proxy's), 3 s.
SimulationOptions satnoise_options(double T = 0.01) {
  SimulationOptions o;
  o.t_end = 3.0;
  o.dt = 0.015;  // rows between samples too (0.015 = 1.5 T)
  o.sample_period = T;
  o.noise = NoiseSettings{};
  o.noise->sigma_p = 0.1;
  o.noise->sigma_v = 0.05;
  o.noise->seed = 7;
  return o;
}

std::string satnoise_csv(const Scenario& scenario, SimulationOptions o, const std::string& name) {
  test::TempFile file(name);
  o.csv_path = file.path();
  simulate(scenario, o);
  return test::slurp(file.path());
}

/// The run's output rows (MemorySink) and its summary.
std::pair<MatrixXd, SimulationSummary> satnoise_rows(const Scenario& scenario, SimulationOptions o) {
  MemorySink sink;
  const SimulationSummary s = simulate(scenario, prepare_simulation(scenario, o), o, sink);
  return {sink.values(), s};
}

double relative_max(const MatrixXd& a, const MatrixXd& b) {
  return (a - b).lpNorm<Eigen::Infinity>() / b.lpNorm<Eigen::Infinity>();
}

TEST(SampledSaturation, InfiniteLimitWithNoiseIsTheNoisyRunBitForBit) {
  const Scenario scenario = paper_scenario();
  SimulationOptions o = satnoise_options();
  const std::string noisy = satnoise_csv(scenario, o, "satnoise-plain.csv");
  o.u_max = ranges::kInfinity;
  EXPECT_EQ(satnoise_csv(scenario, o, "satnoise-inf.csv"), noisy);
  o.links = LinkSettings{};  // and with lossy links
  o.links->loss = 0.2;
  o.u_max.reset();
  const std::string lossy = satnoise_csv(scenario, o, "satnoise-lossy.csv");
  o.u_max = ranges::kInfinity;
  EXPECT_EQ(satnoise_csv(scenario, o, "satnoise-lossy-inf.csv"), lossy);
}

TEST(SampledSaturation, NeverBindingLimitIsTheUnlimitedRunBitForBit) {
  // Peak commanded |u| of the sampled paper run is 1546 m/s^2: a limit of 1e4 never clips, so
  // no sample adds a correction (nor, with anti-windup, a jump): the same bytes.
  const Scenario scenario = paper_scenario();
  SimulationOptions o = satnoise_options();
  const std::string noisy = satnoise_csv(scenario, o, "satnoise-free.csv");
  o.u_max = 1e4;
  EXPECT_EQ(satnoise_csv(scenario, o, "satnoise-1e4.csv"), noisy);
  o.anti_windup = AntiWindup::observer;
  EXPECT_EQ(satnoise_csv(scenario, o, "satnoise-1e4-aw.csv"), noisy);
  const SimulationSummary s = simulate(scenario, o);
  EXPECT_EQ(s.integrator, "sampled-exact-links");
  EXPECT_EQ(s.metrics.saturated_fraction, 0.0);
  EXPECT_FALSE(s.last_saturation_time.has_value());
  // The CVODE sampled path alike: the observer's jumps never act unsaturated.
  SimulationOptions c;
  c.t_end = 3.0;
  c.dt = 0.015;
  c.sample_period = 0.01;
  c.method = SimulationMethod::bdf;  // auto takes the exact transition for the unlimited loop
  const std::string plain = satnoise_csv(scenario, c, "satcvode-free.csv");
  c.u_max = 1e4;
  c.anti_windup = AntiWindup::observer;
  EXPECT_EQ(satnoise_csv(scenario, c, "satcvode-1e4-aw.csv"), plain);
}

TEST(SampledSaturation, NoiselessClippedRunMatchesTheCvodeSampledPath) {
  // sigma = 0 and loss 0: the exact clipped propagator and the CVODE sampled integrator run
  // the same held, clipped input (no kink inside a period). CVODE integrates each period to
  // rtol = atol = 1e-10; over the 300 periods of 3 s the local errors add up, and the clip
  // of each sample is a Lipschitz function of the state, so the rows agree to ~300 x 1e-10
  // relative (measured 3.8e-8 without anti-windup, 8.4e-9 with it): 1e-7 allows the loop's
  // growth while winding up (max|e| grows 10-fold here).
  const Scenario scenario = paper_scenario();
  for (const AntiWindup scheme : {AntiWindup::none, AntiWindup::observer}) {
    SimulationOptions o = satnoise_options();
    o.rtol = o.atol = 1e-10;
    o.noise->sigma_p = 0.0;
    o.noise->sigma_v = 0.0;
    o.links = LinkSettings{};
    o.u_max = 50.0;
    o.anti_windup = scheme;
    const auto [exact, se] = satnoise_rows(scenario, o);
    EXPECT_EQ(se.integrator, "sampled-exact-links");
    o.noise.reset();
    o.links.reset();
    const auto [cvode, sc] = satnoise_rows(scenario, o);
    EXPECT_EQ(sc.integrator, "sampled-cvode-bdf");
    ASSERT_EQ(exact.rows(), cvode.rows());
    EXPECT_LT(relative_max(exact, cvode), 1e-7) << enum_name(scheme);
    EXPECT_GT(se.metrics.saturated_fraction, 0.5);
    // The metrics are recorded from the same output rows in both paths.
    EXPECT_EQ(se.metrics.saturated_fraction, sc.metrics.saturated_fraction);
    ASSERT_TRUE(se.last_saturation_time && sc.last_saturation_time);
    EXPECT_EQ(*se.last_saturation_time, *sc.last_saturation_time);
  }
}

/// sum_{n >= 0} G^n T^{n+1} / (n+1)! (= int_0^T expm(G s) ds), by its Taylor series (||G T|| < 1 here
/// is not needed: the terms decay factorially; 60 terms are beyond double precision for ||G T|| <~ 5).
MatrixXd satnoise_integral_series(const MatrixXd& G, double T) {
  MatrixXd term = MatrixXd::Identity(G.rows(), G.cols()) * T, sum = term;
  for (int n = 1; n < 60; ++n) {
    term = G * term * (T / (n + 1));
    sum += term;
  }
  return sum;
}

TEST(SampledSaturation, OneClippedSampleByHand) {
  // One period from a state with a large z_2 (the held input clips on drone 2's axes), with
  // noise: s(1) = Ad s(0) + c(0) + Gamma(T) b (sat(u) - u) [+ Lambda_d (sat(u) - u) on z_2].
  // The hand side: the unlimited noisy step (the integrator without limits, the same draws),
  // plus the flow of the augmented generator [[hold, b (sat(u) - u)], [0, 0]] minus the free
  // flow (continuous rows), plus the jump with Lambda_d from a Taylor series of int expm(Gc s).
  const Scenario scenario = paper_scenario();
  const NetworkCertificate cert = certify_network(scenario);
  const ClosedLoopSystem system(scenario, cert.graph, cert.design, Coordinates::physical);
  const double T = 0.01;
  const std::vector<double> limits(scenario.drones.size(), 5.0);
  NoiseSettings noise;
  noise.sigma_p = 0.1;
  noise.sigma_v = 0.05;
  noise.seed = 3;
  const StateLayout& s = system.layout();
  VectorXd x0 = system.initial_state();
  x0.segment(s.drones[1].z, 6).setConstant(100.0);
  const std::vector<double> times{0.0, 0.4 * T, T};
  auto run = [&](std::vector<SaturationChannel> channels) {
    std::vector<VectorXd> rows;
    make_unreliable_sampled_integrator(scenario, cert.design, system, T, LinkSettings{}, noise, std::move(channels))
        ->integrate(x0, times, [&](std::size_t, double, const Eigen::Ref<const VectorXd>& x) {
          rows.emplace_back(x);
          return true;
        });
    return rows;
  };
  const std::vector<VectorXd> free_rows = run({});
  const MatrixXd H = sampled_hold_generator(system);
  const Index n = H.rows();
  for (const AntiWindup scheme : {AntiWindup::none, AntiWindup::observer}) {
    const std::vector<SaturationChannel> channels = sampled_saturation_channels(system, cert.design, limits, scheme, T);
    ASSERT_EQ(channels.size(), 12u);
    const std::vector<VectorXd> got = run(channels);
    // The clip of each channel, from u = K z at the sample.
    MatrixXd M = MatrixXd::Zero(n + 1, n + 1);
    M.topLeftCorner(n, n) = H;
    VectorXd jump = VectorXd::Zero(n);
    int clipped = 0;
    for (std::size_t i = 0; i < scenario.drones.size(); ++i) {
      const auto& o = s.drones[i];
      const VectorXd u = cert.design.drones[i].K * x0.segment(o.z, o.z_dim);
      const MatrixXd Ld = satnoise_integral_series(cert.design.drones[i].Gc, T) * anti_windup_gain(cert.design.drones[i]);
      for (Index a = 0; a < 3; ++a) {
        const double w = std::max(-5.0, std::min(5.0, u(a))) - u(a);
        if (w != 0.0) ++clipped;
        M(o.x + 3 + a, n) += w;  // v_ia' += sat(u) - u (no lag)
        if (scheme == AntiWindup::observer) jump.segment(o.z, o.z_dim) += Ld.col(a) * w;
      }
    }
    ASSERT_EQ(clipped, 3);  // drone 2's three axes
    VectorXd xa = VectorXd::Zero(n + 1);
    xa << x0, 1.0;
    VectorXd xf = VectorXd::Zero(n + 1);
    xf << x0, 0.0;
    for (std::size_t r = 1; r < times.size(); ++r) {
      const double tau = times[r];
      const VectorXd flow = ((M * tau).exp() * xa - (M * tau).exp() * xf).head(n);  // the clip's share
      VectorXd expected = free_rows[r] + flow;
      if (r == 2) expected += jump;  // at the sample: the update's jump
      // Rows of norm ~1e3 (the initial offsets) built by two expm's of a 145-state matrix:
      // rounding of ~1e-13 relative; 1e-10 is the margin.
      EXPECT_LT((got[r] - expected).lpNorm<Eigen::Infinity>() / expected.lpNorm<Eigen::Infinity>(), 1e-10)
          << enum_name(scheme) << " row " << r;
      if (r == 1) {  // between samples the discrete states are held exactly
        for (const auto& o : s.drones) EXPECT_TRUE(got[r].segment(o.z, o.z_dim) == free_rows[r].segment(o.z, o.z_dim));
      }
    }
    if (scheme == AntiWindup::observer) {
      EXPECT_GT(jump.lpNorm<Eigen::Infinity>(), 0.0);
    }
  }
}

TEST(SampledSaturation, LimitWithNoiseAndLinksRuns) {
  // The combination once refused: a limit with noise and lossy links, anti-windup on; the
  // summary's saturation metrics are those of the other paths (share of output times with
  // some |u_ia| >= u_max_i, the last such time).
  const Scenario scenario = paper_scenario();
  SimulationOptions o = satnoise_options();
  o.links = LinkSettings{};
  o.links->loss = 0.1;
  o.u_max = 300.0;
  o.anti_windup = AntiWindup::observer;
  const auto [rows, s] = satnoise_rows(scenario, o);
  EXPECT_EQ(s.integrator, "sampled-exact-links");
  EXPECT_GT(s.metrics.saturated_fraction, 0.0);
  EXPECT_LT(s.metrics.saturated_fraction, 1.0);
  ASSERT_TRUE(s.last_saturation_time.has_value());
  EXPECT_TRUE(std::isfinite(s.final_error));
  o.method = SimulationMethod::expm;  // the exact sampled propagator is this path's method
  EXPECT_EQ(simulate(scenario, o).final_error, s.final_error);
}

TEST(SampledSaturation, ObserverBoundsTheWindup) {
  // u_max = 300 m/s^2, T = 0.01 s: without anti-windup the sampled law winds up (1255 m at
  // 60 s, docs/flight-loop.md section 4); with the sampled observer it converges to the
  // sampled law's own residual (about 0.12 m). 20 s: the windup is under way (measured
  // max|e|(20 s) hundreds of m), and the observer run has settled.
  const Scenario scenario = paper_scenario();
  SimulationOptions o;
  o.t_end = 20.0;
  o.dt = 0.05;
  o.sample_period = 0.01;
  o.u_max = 300.0;
  const SimulationSummary wound = simulate(scenario, o);
  o.anti_windup = AntiWindup::observer;
  const SimulationSummary held = simulate(scenario, o);
  EXPECT_EQ(held.integrator, "sampled-cvode-bdf");
  EXPECT_GT(wound.final_error, 50.0);
  EXPECT_LT(held.final_error, 1.0);
  EXPECT_LT(held.peak_error, wound.peak_error);
  ASSERT_TRUE(held.last_saturation_time.has_value());
  EXPECT_LT(*held.last_saturation_time, 10.0);
}

TEST(SampledSaturation, SmallPeriodTendsToTheContinuousObserverRun) {
  // The sampled observer scheme is the ZOH of the continuous one, so the sampled saturated
  // loop tends to the continuous saturated loop as T -> 0, with an O(T) error (the hold and
  // the Euler estimators are first order). Paper scenario, u_max = 300, 4 s (saturated until
  // ~3.4 s). The exact clipped propagator (noise block with sigma 0) at T = 4, 2, 1 ms: the
  // distance to the continuous rows (rtol 1e-10, far below these) must roughly halve per
  // halving of T; a ratio in [0.35, 0.65] accepts a first-order method with an O(T^2) rest.
  const Scenario scenario = paper_scenario();
  SimulationOptions c;
  c.t_end = 4.0;
  c.dt = 0.02;
  c.rtol = c.atol = 1e-10;
  c.u_max = 300.0;
  c.anti_windup = AntiWindup::observer;
  const auto [continuous, cs] = satnoise_rows(scenario, c);
  EXPECT_GT(cs.metrics.saturated_fraction, 0.0);
  std::vector<double> dist;
  for (const double T : {0.004, 0.002, 0.001}) {
    SimulationOptions o = c;
    o.sample_period = T;
    o.noise = NoiseSettings{};
    const auto [rows, s] = satnoise_rows(scenario, o);
    EXPECT_EQ(s.integrator, "sampled-exact-links");
    ASSERT_EQ(rows.rows(), continuous.rows());
    dist.push_back(relative_max(rows, continuous));
  }
  std::cout << "distance to the continuous run at T = 4, 2, 1 ms: " << dist[0] << " " << dist[1] << " " << dist[2] << "\n";
  EXPECT_GT(dist[1] / dist[0], 0.35) << dist[0] << " " << dist[1];
  EXPECT_LT(dist[1] / dist[0], 0.65) << dist[0] << " " << dist[1];
  EXPECT_GT(dist[2] / dist[1], 0.35) << dist[1] << " " << dist[2];
  EXPECT_LT(dist[2] / dist[1], 0.65) << dist[1] << " " << dist[2];
}

}  // namespace
}  // namespace formpursuit
