// Unreliable links, delays and sensor noise in the sampled-data law (model.md sections 11-12;
// loop/unreliable_links.hpp): "off" equals today bit for bit, loss against per-sample lossless
// transitions of the graph without the lost edges, hold and delay against a literal estimator
// update and the lifted delayed map, rho(T, d) and the delay margin, the noise draws and the
// loop's linearity in the noise; the blocks' parsing and refusals; the run metrics.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <numeric>
#include <sstream>

#include "formpursuit/batch/montecarlo.hpp"
#include "formpursuit/batch/sweep.hpp"
#include "formpursuit/core/rng.hpp"
#include "formpursuit/certify/certification.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "formpursuit/loop/unreliable_links.hpp"
#include "formpursuit/model/exosystem.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using test::load_data_scenario;
using test::run_cli;
using test::slurp;
using test::TempFile;

struct Loop {
  Scenario scenario;
  NetworkCertificate cert;
  ClosedLoopSystem system;
  explicit Loop(Scenario s)
      : scenario(std::move(s)), cert(certify_network(scenario)), system(scenario, cert.graph, cert.design, Coordinates::physical) {}
};

/// The states at the samples k = 0..K of a run of `integrator` with output step T.
std::vector<VectorXd> states(Integrator& integrator, const VectorXd& x0, double T, int K) {
  std::vector<double> times;
  for (int k = 0; k <= K; ++k) times.push_back(k * T);
  std::vector<VectorXd> out;
  integrator.integrate(x0, times, [&](std::size_t, double, const Eigen::Ref<const VectorXd>& x) {
    out.emplace_back(x);
    return true;
  });
  return out;
}

std::string csv_of(const Scenario& scenario, SimulationOptions o, const std::string& tag) {
  const TempFile file("links-" + tag + ".csv");
  o.csv_path = file.path();
  simulate(scenario, o);
  return slurp(file.path());
}

SimulationOptions sampled_options(double T = 0.01) {
  SimulationOptions o;
  o.t_end = 3.0;
  o.dt = 0.05;
  o.sample_period = T;
  o.method = SimulationMethod::expm;
  return o;
}

/// The lifted delayed loops of these tests have up to ~2,700 states, and their radii are dense
/// eigenvalue problems: at -O0 under AddressSanitizer each takes minutes (the CI's ASan shards
/// ran past 10 minutes on them). The arithmetic is Eigen's, which the Release suite checks; the
/// sanitizers add nothing here, so the big cases run in Release only.
#if defined(__SANITIZE_ADDRESS__)
#define SKIP_LARGE_LIFTED_LOOP() GTEST_SKIP() << "large dense eigenvalue problems: Release build only"
#else
#define SKIP_LARGE_LIFTED_LOOP() static_cast<void>(0)
#endif

TEST(UnreliableLinks, OffEqualsTheLosslessSampledRunBitForBit) {
  const Scenario s = paper_scenario();
  SimulationOptions plain = sampled_options();
  // Rows between samples too, at three offsets (each distinct offset costs a dense exponential,
  // minutes under the sanitizers at 0.0037's hundred offsets; the arithmetic is the same).
  plain.dt = 0.0025;
  const std::string reference = csv_of(s, plain, "plain");
  SimulationOptions zero = plain;
  zero.links = LinkSettings{};  // loss 0, delay 0
  EXPECT_EQ(csv_of(s, zero, "loss0"), reference);
  zero.links->policy = LossPolicy::hold;
  zero.links->seed = 12345;
  EXPECT_EQ(csv_of(s, zero, "hold0"), reference);
  SimulationOptions quiet = plain;
  quiet.noise = NoiseSettings{};  // sigma 0
  EXPECT_EQ(csv_of(s, quiet, "sigma0"), reference);
  // The same from the file's blocks and simulation.sample_period.
  Scenario file = s;
  file.links = LinkSettings{};
  file.noise = NoiseSettings{};
  file.simulation.sample_period = 0.01;
  SimulationOptions from_file = plain;
  from_file.sample_period.reset();
  from_file.sample_period = SimulationOptions::from_settings(file.simulation).sample_period;
  EXPECT_EQ(csv_of(file, from_file, "file"), reference);
}

TEST(UnreliableLinks, OmitIsTheLosslessTransitionOfTheGraphWithoutTheLostEdges) {
  // Independent of the per-sample corrections: at each sample, the lossless sampled transition
  // of the scenario with that sample's lost edges removed (one cached Ad per lost-edge mask).
  const Loop L(paper_scenario());
  const double T = 0.01;
  LinkSettings links;
  links.loss = 0.3;
  links.seed = 7;
  auto integrator = make_unreliable_sampled_integrator(L.scenario, L.cert.design, L.system, T, links, NoiseSettings{});
  const int K = 400;
  const auto run = states(*integrator, L.system.initial_state(), T, K);
  std::map<unsigned, MatrixXd> cache;
  VectorXd x = L.system.initial_state();
  double err = 0.0, scale = 0.0;
  int lost_total = 0;
  for (int k = 0; k < K; ++k) {
    unsigned mask = 0;
    for (std::size_t e = 0; e < L.scenario.edges.size(); ++e)
      if (link_lost(links, static_cast<std::uint64_t>(k), e)) mask |= 1u << e, ++lost_total;
    auto it = cache.find(mask);
    if (it == cache.end()) {
      Scenario cut = L.scenario;
      cut.edges.clear();
      for (std::size_t e = 0; e < L.scenario.edges.size(); ++e)
        if (!(mask & (1u << e))) cut.edges.push_back(L.scenario.edges[e]);
      const GraphAnalysis g = analyze_graph(cut);
      const ClosedLoopSystem sys(cut, g, L.cert.design, Coordinates::physical);
      ASSERT_EQ(sys.dim(), L.system.dim());
      it = cache.emplace(mask, sampled_transition(cut, g, L.cert.design, sys, T)).first;
    }
    x = it->second * x;
    err = std::max(err, (x - run[static_cast<std::size_t>(k + 1)]).lpNorm<Eigen::Infinity>());
    scale = std::max(scale, x.lpNorm<Eigen::Infinity>());
  }
  EXPECT_GT(lost_total, 300);  // 0.3 * 4 edges * 400 samples = 480 expected
  // Rounding only: the two compute the same products in another order (1e-12 of the state).
  EXPECT_LE(err, 1e-12 * scale) << err << " vs " << scale;
}

/// The literal estimator update of model.md section 11 for sample k (omit or hold, delay d),
/// from the run's states: eta_i(k+1) and (blind) theta_i(k+1) of every drone.
struct Literal {
  const Loop& L;
  LinkSettings links;
  std::vector<std::pair<VectorXd, VectorXd>> held;  // per edge (eta, rhat)

  VectorXd message(const VectorXd& x, std::size_t j) const {
    const auto& o = L.system.layout().drones[j];
    const auto& s = L.system.layout();
    const MatrixXd Pi = target_Pi(L.scenario.target.order);
    VectorXd m(6);
    m.head<3>() = x.segment<3>(o.eta);
    if (o.theta >= 0) m.tail<3>() = Pi * x.segment(o.theta, s.v0_dim);
    else m.tail<3>() = x.segment<3>(o.eta) - (x.segment<3>(o.x) - Pi * x.segment(s.v0, s.v0_dim));
    return m;
  }
  /// Max deviation of the run's eta/theta at k + 1 from the literal update.
  double check(const std::vector<VectorXd>& run, int k, double T) {
    const auto& s = L.system.layout();
    const MatrixXd Pi = target_Pi(L.scenario.target.order), Ups = target_Ups(L.scenario.target.order);
    const MatrixXd& F = L.cert.design.riccati.F;
    const VectorXd& x = run[static_cast<std::size_t>(k)];
    const int sent = std::max(0, k - static_cast<int>(links.delay_samples));
    std::vector<VectorXd> deta(s.drones.size(), VectorXd::Zero(3)), dth(s.drones.size(), VectorXd::Zero(s.v0_dim));
    for (std::size_t e = 0; e < L.scenario.edges.size(); ++e) {
      const std::size_t j = static_cast<std::size_t>(L.scenario.index_of(L.scenario.edges[e].from));
      const std::size_t i = static_cast<std::size_t>(L.scenario.index_of(L.scenario.edges[e].to));
      const double a = L.scenario.edges[e].weight;
      if (k == 0) held[e] = {message(run[0], j).head<3>(), message(run[0], j).tail<3>()};
      VectorXd eta_j, rhat_j;
      if (!link_lost(links, static_cast<std::uint64_t>(k), e)) {
        const VectorXd m = message(run[static_cast<std::size_t>(sent)], j);
        eta_j = m.head<3>();
        rhat_j = m.tail<3>();
        held[e] = {eta_j, rhat_j};
      } else if (links.policy == LossPolicy::hold) {
        eta_j = held[e].first;
        rhat_j = held[e].second;
      } else {
        continue;
      }
      const auto& oi = s.drones[i];
      const auto& oj = s.drones[j];
      deta[i] += a * (eta_j - x.segment<3>(oi.eta) - (x.segment<3>(oj.x) - x.segment<3>(oi.x)));
      if (oi.theta >= 0) dth[i] += a * F * (rhat_j - Pi * x.segment(oi.theta, s.v0_dim));
    }
    double dev = 0.0;
    const VectorXd& next = run[static_cast<std::size_t>(k + 1)];
    for (std::size_t i = 0; i < s.drones.size(); ++i) {
      const auto& o = s.drones[i];
      const VectorXd eta = x.segment<3>(o.eta) + T * (x.segment<3>(o.x + 3) + L.scenario.gains.mu_eta * deta[i]);
      dev = std::max(dev, (eta - next.segment<3>(o.eta)).lpNorm<Eigen::Infinity>());
      if (o.theta >= 0) {
        const VectorXd th = x.segment(o.theta, s.v0_dim) +
                            T * (Ups * x.segment(o.theta, s.v0_dim) + L.scenario.gains.mu_theta * dth[i]);
        dev = std::max(dev, (th - next.segment(o.theta, s.v0_dim)).lpNorm<Eigen::Infinity>());
      }
    }
    return dev;
  }
};

void expect_literal(const Loop& L, LinkSettings links, int K) {
  const double T = 0.01;
  auto integrator = make_unreliable_sampled_integrator(L.scenario, L.cert.design, L.system, T, links, NoiseSettings{});
  const auto run = states(*integrator, L.system.initial_state(), T, K);
  Literal lit{L, links, std::vector<std::pair<VectorXd, VectorXd>>(L.scenario.edges.size())};
  double dev = 0.0, scale = 0.0;
  for (int k = 0; k < K; ++k) {
    dev = std::max(dev, lit.check(run, k, T));
    scale = std::max(scale, run[static_cast<std::size_t>(k)].lpNorm<Eigen::Infinity>());
  }
  // The same sums in another order: rounding of the state's size (1e-12 relative).
  EXPECT_LE(dev, 1e-12 * scale) << "policy " << enum_name(links.policy) << " loss " << links.loss << " delay "
                                << links.delay_samples;
}

TEST(UnreliableLinks, HoldOmitAndDelayFollowTheLiteralEstimatorUpdate) {
  const Loop L(paper_scenario());
  LinkSettings l;
  l.seed = 3;
  l.loss = 0.4;
  l.policy = LossPolicy::hold;
  expect_literal(L, l, 300);
  l.policy = LossPolicy::omit;
  expect_literal(L, l, 300);
  l.delay_samples = 5;
  expect_literal(L, l, 300);
  l.policy = LossPolicy::hold;
  expect_literal(L, l, 300);
  l.loss = 0.0;
  expect_literal(L, l, 300);
  l.loss = 1.0;  // every message lost: hold keeps the k = 0 messages for ever
  expect_literal(L, l, 100);
}

TEST(UnreliableLinks, DelayedRunIsTheLiftedDelayedMap) {
  const Loop L(load_data_scenario("swarm-6.json"));
  const double T = 0.01;
  const long d = 4;
  LinkSettings links;
  links.delay_samples = d;
  auto integrator = make_unreliable_sampled_integrator(L.scenario, L.cert.design, L.system, T, links, NoiseSettings{});
  const int K = 300;
  const auto run = states(*integrator, L.system.initial_state(), T, K);
  const MatrixXd M = delayed_sampled_transition(L.scenario, L.cert.design, L.system, T, d);
  const Index n = L.system.dim(), m = 6 * static_cast<Index>(L.scenario.drones.size());
  ASSERT_EQ(M.rows(), n + m * d);
  // Messages before k = 0 are the k = 0 ones: the buffer starts full of m(0).
  Literal lit{L, links, {}};
  VectorXd y(M.rows());
  y.head(n) = L.system.initial_state();
  for (std::size_t j = 0; j < L.scenario.drones.size(); ++j) {
    const VectorXd m0 = lit.message(y.head(n), j);
    for (long l = 0; l < d; ++l) y.segment(n + m * l + 6 * static_cast<Index>(j), 6) = m0;
  }
  double err = 0.0, scale = 0.0;
  for (int k = 0; k < K; ++k) {
    y = M * y;
    err = std::max(err, (y.head(n) - run[static_cast<std::size_t>(k + 1)]).lpNorm<Eigen::Infinity>());
    scale = std::max(scale, y.lpNorm<Eigen::Infinity>());
  }
  EXPECT_LE(err, 1e-11 * scale) << err;
}

/// The paper's graph with the edge 2 -> 3 added: the cycle 3 -> 4 -> 2 -> 3 (a small cyclic case).
Scenario paper_with_a_cycle() {
  Scenario s = paper_scenario();
  s.edges.push_back(Edge{2, 3, 1.0});
  return s;
}

TEST(UnreliableLinks, UndelayedRadiusIsTheSampledLoopsRadius) {
  // Against a direct eigenvalue computation of the full transition Ad: the largest |lambda|
  // off the unit circle (the neutral modes: exosystem Jordan blocks, whose computed
  // eigenvalues scatter by eps^(1/3) ~ 1e-5 around 1, and the consensus's 1; every other
  // |lambda| here is below 0.9975, so 1 - 1e-4 separates them).
  for (const char* name : {"paper-sec4.json", "swarm-6.json"}) {
    const Loop L(load_data_scenario(name));
    for (double T : {0.01, 0.02}) {
      const double rho = delayed_sampled_radius(L.scenario, L.cert.design, L.system, T, 0);
      const Eigen::VectorXcd ev = sampled_transition(L.scenario, L.cert.graph, L.cert.design, L.system, T).eigenvalues();
      double direct = 0.0;
      for (const auto& z : ev)
        if (std::abs(std::abs(z) - 1.0) > 1e-4) direct = std::max(direct, std::abs(z));
      EXPECT_NEAR(rho, direct, 1e-8) << name << " T " << T;
    }
  }
  // On the paper's graph also section 3's block radii (there the seer's block is the largest).
  const Loop P(paper_scenario());
  EXPECT_NEAR(delayed_sampled_radius(P.scenario, P.cert.design, P.system, 0.01, 0),
              sampled_stability(P.scenario, P.cert, 0.01).spectral_radius, 1e-8);
}

TEST(UnreliableLinks, DelaysCannotDestabiliseTheAcyclicPaperGraph) {
  SKIP_LARGE_LIFTED_LOOP();
  const Loop L(paper_scenario());
  const double T = 0.01;
  const double rho0 = delayed_sampled_radius(L.scenario, L.cert.design, L.system, T, 0);
  for (long d : {1L, 3L, 10L})
    EXPECT_NEAR(delayed_sampled_radius(L.scenario, L.cert.design, L.system, T, d), rho0, 1e-8) << d;
  const DelayMargin m = delay_margin(L.scenario, L.cert, T, 3);
  EXPECT_TRUE(m.acyclic);
  EXPECT_TRUE(m.unbounded());
  EXPECT_FALSE(m.d_max.has_value());
  EXPECT_NEAR(m.radius, rho0, 1e-8);
}

TEST(UnreliableLinks, DelayMarginOfACyclicGraphIsTheFirstCrossing) {
  SKIP_LARGE_LIFTED_LOOP();
  const Loop L(paper_with_a_cycle());
  const double T = 0.01;
  const DelayMargin m = delay_margin(L.scenario, L.cert, T, 0);
  EXPECT_FALSE(m.acyclic);
  ASSERT_TRUE(m.d_max.has_value()) << "search limit " << m.search_limit;
  ASSERT_GE(*m.d_max, 0);
  const long d = *m.d_max;
  EXPECT_EQ(d, 29);  // measured: rho(T, 29) = 0.999816, rho(T, 30) = 1.00026
  EXPECT_LT(delayed_sampled_radius(L.scenario, L.cert.design, L.system, T, d), 1.0);
  EXPECT_GE(delayed_sampled_radius(L.scenario, L.cert.design, L.system, T, d + 1), 1.0);
}

TEST(UnreliableLinks, RadiusOfAnUnstableDelayIsTheSimulatedGrowth) {
  SKIP_LARGE_LIFTED_LOOP();
  const Loop L(paper_with_a_cycle());
  const double T = 0.01;
  const long d = 58;  // twice the margin: rho(T, 58) = 1.00547 (measured)
  const double rho = delayed_sampled_radius(L.scenario, L.cert.design, L.system, T, d);
  ASSERT_GT(rho, 1.0);
  LinkSettings links;
  links.delay_samples = d;
  auto integrator = make_unreliable_sampled_integrator(L.scenario, L.cert.design, L.system, T, links, NoiseSettings{});
  // Long enough for the growing mode to dominate everything bounded (the exosystem's modes)
  // by e^60: the growth over the last quarter, (||x(K)|| / ||x(k1)||)^(1 / (K - k1)).
  const int K = static_cast<int>(std::ceil(60.0 / std::log(rho)));
  const auto run = states(*integrator, L.system.initial_state(), T, K);
  const int k1 = K - K / 4;
  const double growth = std::pow(run[static_cast<std::size_t>(K)].norm() / run[static_cast<std::size_t>(k1)].norm(), 1.0 / (K - k1));
  // The dominant pair is complex (the norm oscillates with its angle) and a subdominant mode of
  // nearly the same modulus decays only slowly relative to it: 2 % of the rate rho - 1.
  EXPECT_NEAR(growth, rho, 0.02 * (rho - 1.0)) << "d " << d << " K " << K;
}

TEST(UnreliableLinks, NoiseDrawsAreStandardNormal) {
  const int n = 200000;
  double sum = 0.0, sum_sq = 0.0;
  for (int k = 0; k < n / 3; ++k) {
    const Eigen::Vector3d z = noise_normal3(9, static_cast<std::uint64_t>(k), link_noise_stream(2));
    sum += z.sum();
    sum_sq += z.squaredNorm();
  }
  const double count = 3.0 * (n / 3);
  const double mean = sum / count, var = sum_sq / count - mean * mean;
  // 5 standard errors: of the mean 1 / sqrt(n), of the variance sqrt(2 / n) (normal draws).
  EXPECT_LE(std::abs(mean), 5.0 / std::sqrt(count));
  EXPECT_LE(std::abs(var - 1.0), 5.0 * std::sqrt(2.0 / count));
  // Distinct streams are independent draws.
  EXPECT_NE(noise_normal3(9, 5, seer_noise_stream(4, 0))(0), noise_normal3(9, 5, velocity_noise_stream(4, 4, 0))(0));
}

TEST(UnreliableLinks, TheLoopIsLinearInTheNoise) {
  // Same seed, sigma and 2 sigma: the deviation from the noiseless run doubles exactly
  // (up to rounding), for position and velocity noise alike; and rms_error grows with sigma.
  const Loop L(paper_scenario());
  const double T = 0.01;
  const int K = 500;
  auto run_with = [&](double sp, double sv) {
    NoiseSettings n;
    n.sigma_p = sp;
    n.sigma_v = sv;
    n.seed = 4;
    auto integ = make_unreliable_sampled_integrator(L.scenario, L.cert.design, L.system, T, LinkSettings{}, n);
    return states(*integ, L.system.initial_state(), T, K);
  };
  const auto clean = run_with(0, 0), one = run_with(0.1, 0.05), two = run_with(0.2, 0.1);
  double dev = 0.0, nonlin = 0.0, scale = 0.0;
  for (int k = 0; k <= K; ++k) {
    const VectorXd d1 = one[static_cast<std::size_t>(k)] - clean[static_cast<std::size_t>(k)];
    const VectorXd d2 = two[static_cast<std::size_t>(k)] - clean[static_cast<std::size_t>(k)];
    dev = std::max(dev, d1.lpNorm<Eigen::Infinity>());
    nonlin = std::max(nonlin, (d2 - 2.0 * d1).lpNorm<Eigen::Infinity>());
    scale = std::max(scale, clean[static_cast<std::size_t>(k)].lpNorm<Eigen::Infinity>());
  }
  EXPECT_GT(dev, 1e-3);
  // Differences of states of size `scale`: rounding of 1e-13 scale per sample, accumulated.
  EXPECT_LE(nonlin, 1e-10 * scale) << nonlin << " vs deviation " << dev;
}

TEST(UnreliableLinks, RmsErrorRatioAtTwoSigmas) {
  // Large sigmas, so the deterministic O(T) error (0.12 m at t >= 30 s) is small beside the noise's:
  // the RMS error is then nearly proportional to sigma_p; the ratio of two sigmas is 2
  // within the deterministic part's share, a few per cent.
  const Scenario s = paper_scenario();
  SimulationOptions o = sampled_options();
  o.t_end = 60.0;  // the last half [30, 60] s: the transient has settled (11.95 s continuous)
  o.noise = NoiseSettings{};
  o.noise->sigma_p = 5.0;
  const double r1 = simulate(s, o).metrics.rms_error;
  o.noise->sigma_p = 10.0;
  const double r2 = simulate(s, o).metrics.rms_error;
  EXPECT_NEAR(r2 / r1, 2.0, 0.1) << r1 << " " << r2;
}

TEST(UnreliableLinks, BlocksAreParsedAndNeedTheSampledLaw) {
  const std::string paper(embedded_paper_scenario());
  auto with = [&](const std::string& extra) {
    std::string text = paper;
    const auto brace = text.rfind('}');
    return text.substr(0, brace) + ", " + extra + "}";
  };
  const Scenario s = parse_scenario(
      with(R"("links": {"loss": 0.25, "policy": "hold", "delay_samples": 3, "seed": 18446744073709551615},
               "noise": {"sigma_p": 0.1, "sigma_v": 0.05, "seed": 2})"));
  ASSERT_TRUE(s.links && s.noise);
  EXPECT_EQ(s.links->loss, 0.25);
  EXPECT_EQ(s.links->policy, LossPolicy::hold);
  EXPECT_EQ(s.links->delay_samples, 3);
  EXPECT_EQ(s.links->seed, 18446744073709551615ULL);
  EXPECT_EQ(s.noise->sigma_p, 0.1);
  EXPECT_EQ(s.noise->sigma_v, 0.05);
  EXPECT_EQ(s.noise->seed, 2u);
  auto path_of = [&](const std::string& extra) {
    try {
      parse_scenario(with(extra));
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(path_of(R"("links": {"loss": 1.5})").find("links.loss"), std::string::npos);
  EXPECT_NE(path_of(R"("links": {"policy": "drop"})").find("links.policy"), std::string::npos);
  EXPECT_NE(path_of(R"("links": {"delay_samples": 2.5})").find("links.delay_samples"), std::string::npos);
  EXPECT_NE(path_of(R"("links": {"delay_samples": 10001})").find("links.delay_samples"), std::string::npos);
  EXPECT_NE(path_of(R"("links": {"seed": -1})").find("links.seed"), std::string::npos);
  EXPECT_NE(path_of(R"("noise": {"sigma_p": -0.1})").find("noise.sigma_p"), std::string::npos);
  EXPECT_NE(path_of(R"("noise": {"sigma": 0.1})").find("noise.sigma"), std::string::npos);
  // Without the sampled law: exit 3 naming the block.
  SimulationOptions o;
  o.t_end = 1.0;
  try {
    simulate(s, o);
    FAIL() << "accepted links without a sample period";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("links"), std::string::npos) << e.what();
  }
  Scenario only_noise = s;
  only_noise.links.reset();
  EXPECT_THROW(simulate(only_noise, o), ScenarioError);
  // The CVODE sampled integrator does not step the realisation: refused, not ignored.
  o.sample_period = 0.01;
  o.method = SimulationMethod::bdf;
  EXPECT_THROW(simulate(s, o), UsageError);
  o.method = SimulationMethod::expm;
  o.verify = true;
  EXPECT_THROW(simulate(s, o), UsageError);
}

TEST(UnreliableLinks, CommandLineOptionsOverrideTheFile) {
  const auto bad = run_cli("simulate --loss 1.5 --sample-period 0.01 --t-end 0.1");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--loss"), std::string::npos) << bad.err;
  const auto no_T = run_cli("simulate --loss 0.1 --t-end 0.1");
  EXPECT_EQ(no_T.exit_code, 2);
  EXPECT_NE(no_T.err.find("--sample-period"), std::string::npos) << no_T.err;
  const auto policy = run_cli("simulate --loss-policy keep --sample-period 0.01 --t-end 0.1");
  EXPECT_EQ(policy.exit_code, 2);
  const auto ok = run_cli("simulate --loss 0.2 --loss-policy hold --delay-samples 2 --link-seed 5 --noise-p 0.1 "
                          "--noise-v 0.05 --noise-seed 3 --sample-period 0.01 --t-end 1");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("links: loss 0.2 per link and sample (policy hold), delay 2 samples, seed 5"), std::string::npos)
      << ok.out;
  EXPECT_NE(ok.out.find("noise: sigma_p 0.1 m, sigma_v 0.05 m/s, seed 3"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("integrator: sampled-exact-links"), std::string::npos) << ok.out;
}

TEST(UnreliableLinks, SweepOverDelayLossAndSigma) {
  Scenario s = load_data_scenario("swarm-6.json");
  SweepSpec spec{"delay", 0.0, 2.0, 3, false};
  EXPECT_THROW(SweepEvaluator(s, spec), UsageError);  // no simulation.sample_period
  s.simulation.sample_period = 0.01;
  const SweepEvaluator delay(s, spec);
  ASSERT_TRUE(delay.has_radii());
  const Loop L(s);
  for (std::uint64_t k = 0; k < 3; ++k) {
    const SweepPoint p = delay.evaluate(k);
    const double rho = delayed_sampled_radius(s, L.cert.design, L.system, 0.01, static_cast<long>(k));
    ASSERT_TRUE(p.radii);
    EXPECT_EQ(p.radii->spectral, rho);
    EXPECT_EQ(p.network_abscissa, std::log(rho) / 0.01);
    EXPECT_EQ(p.stable, rho < 1.0);
  }
  EXPECT_THROW(SweepEvaluator(s, SweepSpec{"delay", 0.0, 1.0, 3, false}), UsageError);  // 0.5 samples
  EXPECT_THROW(SweepEvaluator(s, SweepSpec{"loss", 0.0, 1.5, 2, false}), UsageError);
  // --simulate: the point's metrics are the run's with that loss (loss 0: the lossless run's).
  Scenario paper = paper_scenario();
  paper.simulation.sample_period = 0.01;
  paper.simulation.t_end = 2.0;
  const SweepEvaluator loss(paper, SweepSpec{"loss", 0.0, 0.5, 2, true});
  const std::string header = loss.header();
  EXPECT_NE(header.find(",final_error,settling_time,peak_u,converged,rms_error,saturated_fraction,spectral_radius"), std::string::npos) << header;
  const SweepPoint p0 = loss.evaluate(0), p1 = loss.evaluate(1);
  SimulationOptions o = SimulationOptions::from_settings(paper.simulation);
  const SimulationSummary lossless = simulate(paper, o);
  EXPECT_EQ(p0.simulation->final_error, lossless.final_error);
  EXPECT_EQ(p0.simulation->run.rms_error, lossless.metrics.rms_error);
  Scenario lossy = paper;
  lossy.links = LinkSettings{};
  lossy.links->loss = 0.5;
  EXPECT_EQ(p1.simulation->final_error, simulate(lossy, o).final_error);
  EXPECT_NE(p1.simulation->final_error, p0.simulation->final_error);
  // A row decodes to the same numbers (resume).
  const std::vector<double> v = loss.numbers(p1);
  EXPECT_EQ(loss.numbers(loss.point(v)), v);
}

TEST(UnreliableLinks, MonteCarloVariesLinkSeedsAndLoss) {
  Scenario s = paper_scenario();
  s.simulation.t_end = 1.0;
  MonteCarloSpec spec;
  spec.seed = 11;
  spec.loss = Distribution::parse("uniform:0:0.5", "--loss-dist");
  spec.vary_seeds = true;
  EXPECT_THROW(MonteCarloEvaluator(s, spec), UsageError);  // needs --simulate
  spec.simulate = true;
  EXPECT_THROW(MonteCarloEvaluator(s, spec), UsageError);  // needs simulation.sample_period
  s.simulation.sample_period = 0.01;
  const MonteCarloEvaluator ev(s, spec);
  const std::size_t N = s.drones.size();
  for (std::uint64_t k : {0u, 1u, 7u}) {
    const SampleResult r = ev.evaluate(k);
    ASSERT_TRUE(r.parameters.loss && r.parameters.link_seed);
    EXPECT_EQ(*r.parameters.link_seed, counter_bits(11, k, link_seed_stream(N), 0));
    EXPECT_EQ(*r.parameters.noise_seed, counter_bits(11, k, noise_seed_stream(N), 0));
    EXPECT_GE(*r.parameters.loss, 0.0);
    EXPECT_LE(*r.parameters.loss, 0.5);
    // The sample is the run of the scenario with that loss and seed.
    Scenario one = s;
    one.links = LinkSettings{};
    one.links->loss = *r.parameters.loss;
    one.links->seed = *r.parameters.link_seed;
    EXPECT_EQ(r.simulation->final_error, simulate(one, SimulationOptions::from_settings(one.simulation)).final_error);
  }
  const std::string header = ev.header();
  EXPECT_NE(header.find(",rms_error,saturated_fraction,loss,link_seed,noise_seed\n"), std::string::npos) << header;
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), static_cast<long>(ev.columns() - 1));
  spec.loss = Distribution::parse("normal:0.1:0.01", "--loss-dist");
  EXPECT_THROW(MonteCarloEvaluator(s, spec), UsageError);
}

TEST(RunMetrics, ConvergedAndRmsErrorFromTheRows) {
  const Scenario s = paper_scenario();
  SimulationOptions o;
  o.t_end = 30.0;
  o.dt = 0.5;
  const TempFile file("metrics.csv");
  o.csv_path = file.path();
  const SimulationSummary summary = simulate(s, o);
  // max|e| per row from the CSV's e columns, then the definitions of run/run_metrics.hpp.
  std::istringstream in(slurp(file.path()));
  std::string line;
  std::getline(in, line);
  const auto header = split_text(line, ',');
  std::vector<std::string> names(header.begin(), header.end());
  std::vector<double> maxe;
  while (std::getline(in, line)) {
    const auto f = split_text(line, ',');
    double m = 0.0;
    for (std::size_t c = 0; c < names.size(); ++c)
      if (names[c].rfind("e", 0) == 0 && names[c].size() > 1 && names[c][1] != 't') m = std::max(m, std::abs(std::stod(std::string(f[c]))));
    maxe.push_back(m);
  }
  ASSERT_EQ(maxe.size(), 61u);
  double sum = 0.0;
  for (std::size_t k = maxe.size() / 2; k < maxe.size(); ++k) sum += maxe[k] * maxe[k];
  const double rms = std::sqrt(sum / static_cast<double>(maxe.size() - maxe.size() / 2));
  EXPECT_NEAR(summary.metrics.rms_error, rms, 1e-12 * rms + 1e-300);
  EXPECT_EQ(summary.metrics.converged, maxe.back() <= 0.01 * maxe.front());
  EXPECT_TRUE(summary.metrics.converged);
  const auto cli = run_cli("simulate --t-end 30 --dt 0.5");
  EXPECT_NE(cli.out.find("converged (max|e| final <= 1 % of initial): yes"), std::string::npos) << cli.out;
}

}  // namespace
}  // namespace formpursuit
