// Actuator limits (model.md section 12): the saturated CVODE integrator's kinks, the saturated
// paper loop against an independent piecewise-exact integration, u_max = inf bit for bit, the
// sampled law's clipping, the refusals and the file/option reading.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "formpursuit/loop/saturation.hpp"
#include "formpursuit/model/ranges.hpp"
#include "formpursuit/ode/integrate.hpp"
#include "formpursuit/run/output_sink.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
constexpr double pi = std::numbers::pi;

/// x1' = x2, x2' = -x1 (u = x1 = sin t from x(0) = (0, 1, 0)), x3' = sat(u) with limit L.
SaturatedLinearSystem sine_system(double L) {
  std::vector<Eigen::Triplet<double>> t{{0, 1, 1.0}, {1, 0, -1.0}, {2, 0, 1.0}};
  SaturatedLinearSystem s;
  s.A.resize(3, 3);
  s.A.setFromTriplets(t.begin(), t.end());
  SaturationChannel c;
  c.gain = {{0, 1.0}};
  c.input = {{2, 1.0}};
  c.limit = L;
  s.channels.push_back(c);
  return s;
}

/// int_0^t sat(sin s) ds with sat at 1/2: kinks at pi/6, 5pi/6, 7pi/6, 11pi/6 (mod 2 pi).
double integral_sat_sine(double t) {
  const double L = 0.5;
  const double k[] = {0.0, pi / 6, 5 * pi / 6, 7 * pi / 6, 11 * pi / 6, 2 * pi};
  double total = 0.0;
  double base = 0.0;
  while (t - base > 2 * pi) {  // a whole period integrates to zero (odd symmetry)
    base += 2 * pi;
  }
  const double tau = t - base;
  for (int p = 0; p < 5; ++p) {
    const double a = k[p], b = std::min(k[p + 1], tau);
    if (b <= a) break;
    if (p == 1) total += L * (b - a);
    else if (p == 3) total -= L * (b - a);
    else total += std::cos(a) - std::cos(b);
  }
  return total;
}

TEST(SaturatedCvode, RootsFireAtTheClosedFormKinks) {
  SaturatedLinearSystem s = sine_system(0.5);
  std::vector<std::pair<double, int>> kinks;
  s.on_kink = [&](double t, std::size_t c, int side) {
    EXPECT_EQ(c, 0u);
    kinks.emplace_back(t, side);
  };
  CvodeOptions o;
  o.rtol = 1e-12;
  o.atol = 1e-12;
  auto integ = make_saturated_cvode_integrator(s, o);
  EXPECT_EQ(integ->name(), "cvode-bdf-saturated");
  const std::vector<double> times = output_times(7.0, 0.25);
  double worst = 0.0;
  const VectorXd x0 = (VectorXd(3) << 0.0, 1.0, 0.0).finished();
  const IntegrationResult r = integ->integrate(x0, times, [&](std::size_t, double t, const Eigen::Ref<const VectorXd>& x) {
    worst = std::max(worst, std::abs(x(2) - integral_sat_sine(t)));
    return true;
  });
  EXPECT_EQ(r.outputs, times.size());
  // sin t = +-1/2 at pi/6 (enter +), 5pi/6 (leave), 7pi/6 (enter -), 11pi/6 (leave), 13pi/6 (enter +).
  const std::vector<std::pair<double, int>> expected{{pi / 6, 1}, {5 * pi / 6, 0}, {7 * pi / 6, -1}, {11 * pi / 6, 0}, {13 * pi / 6, 1}};
  ASSERT_EQ(kinks.size(), expected.size());
  for (std::size_t k = 0; k < kinks.size(); ++k) {
    // CVODE locates a root to ~100 ulp of t (its ttol), and the oscillator itself is integrated
    // to rtol 1e-12 over ~7 s: 1e-9 s leaves both a wide margin and catches a missed kink.
    EXPECT_NEAR(kinks[k].first, expected[k].first, 1e-9) << k;
    EXPECT_EQ(kinks[k].second, expected[k].second) << k;
  }
  EXPECT_EQ(r.stats.restarts, 5);
  // x3 = int sat(sin): exact to the integration tolerance (7 s of rtol 1e-12 around 1).
  EXPECT_LT(worst, 1e-9);
}

TEST(SaturatedCvode, RefusesBadChannels) {
  SaturatedLinearSystem s = sine_system(0.5);
  s.channels[0].limit = 0.0;
  EXPECT_THROW(make_saturated_cvode_integrator(s), std::invalid_argument);
  s = sine_system(0.5);
  s.channels[0].gain = {{3, 1.0}};
  EXPECT_THROW(make_saturated_cvode_integrator(s), std::invalid_argument);
  s = sine_system(0.5);
  CvodeOptions o;
  o.linear_solver = LinearSolverKind::gmres;
  EXPECT_THROW(make_saturated_cvode_integrator(s, o), std::invalid_argument);
}

/// An independent integration of x' = A x + sum_c b_c (sat(g_c x) - g_c x): on each piece (a
/// fixed set of saturated sides) the field is affine, propagated exactly by the exponential of
/// the augmented matrix [[A_S, c_S], [0, 0]] over substeps of h; a kink inside a substep is
/// located by bisection (to 1e-8 s) with exact propagation, and the piece changes there. The
/// field is continuous across a kink, so an error d in the kink time moves the state by
/// O(d^2 |x''|): 1e-8 s is far below the 1e-7 asked of the comparison.
class PiecewiseExact {
 public:
  PiecewiseExact(const SaturatedLinearSystem& s) : A_(MatrixXd(s.A)), ch_(s.channels) {}

  std::vector<VectorXd> run(const VectorXd& x0, const std::vector<double>& times, double h) {
    std::vector<VectorXd> out{x0};
    VectorXd x = x0;
    std::vector<int> side = sides(x);
    double t = times.front();
    for (std::size_t k = 1; k < times.size(); ++k) {
      while (t < times[k] - 1e-14) {
        const double step = std::min(h, times[k] - t);
        VectorXd y = step == h ? propagate_cached(x, side, h) : propagate(x, side, step);
        if (sides_after(y, side) == side) {
          x = y;
          t += step;
          continue;
        }
        // Bisection: the first kink lies in (lo, lo + step 2^-(j-1)] before halving j, so the
        // midpoints are lo + step 2^-j and x(mid) = expm(M step 2^-j) x(lo): a ladder of J
        // exponentials from the finest one by squaring (one exponential and J products per
        // kink instead of J exponentials; the squarings' rounding, ~2^J eps ~ 1e-9 relative
        // at J = 23, is far below the comparison's 1e-7).
        int J = 0;
        while (std::ldexp(step, -J) > 1e-8) ++J;
        std::vector<MatrixXd> ladder(static_cast<std::size_t>(J) + 1);
        ladder[static_cast<std::size_t>(J)] = (augmented(side) * std::ldexp(step, -J)).exp();
        for (int j = J - 1; j >= 1; --j)
          ladder[static_cast<std::size_t>(j)] = ladder[static_cast<std::size_t>(j) + 1] * ladder[static_cast<std::size_t>(j) + 1];
        double lo = 0.0;
        VectorXd x_lo = x;
        for (int j = 1; j <= J; ++j) {
          VectorXd y = apply(ladder[static_cast<std::size_t>(j)], x_lo);
          if (sides_after(y, side) == side) {
            lo += std::ldexp(step, -j);
            x_lo = std::move(y);
          }
        }
        x = apply(ladder[static_cast<std::size_t>(J)], x_lo);  // at hi = lo + step 2^-J
        side = sides_after(x, side);
        t += lo + std::ldexp(step, -J);
        ++kinks;
      }
      out.push_back(x);
    }
    return out;
  }
  int kinks{0};

 private:
  double u(std::size_t c, const VectorXd& x) const {
    double v = 0.0;
    for (const auto& [j, g] : ch_[c].gain) v += g * x(j);
    return v;
  }
  std::vector<int> sides(const VectorXd& x) const {
    std::vector<int> s(ch_.size());
    for (std::size_t c = 0; c < ch_.size(); ++c) s[c] = u(c, x) > ch_[c].limit ? 1 : (u(c, x) < -ch_[c].limit ? -1 : 0);
    return s;
  }
  /// The sides at x given the piece's: a saturated side is kept while s u >= limit.
  std::vector<int> sides_after(const VectorXd& x, const std::vector<int>& now) const {
    std::vector<int> s = now;
    for (std::size_t c = 0; c < ch_.size(); ++c) {
      const double v = u(c, x), L = ch_[c].limit;
      if (now[c] == 0) s[c] = v > L ? 1 : (v < -L ? -1 : 0);
      else if (now[c] * v < L) s[c] = v > L ? 1 : (v < -L ? -1 : 0);
    }
    return s;
  }
  VectorXd propagate_cached(const VectorXd& x, const std::vector<int>& side, double h) {
    auto it = cache_.find(side);
    if (it == cache_.end()) it = cache_.emplace(side, (augmented(side) * h).exp()).first;
    VectorXd xa(x.size() + 1);
    xa << x, 1.0;
    return (it->second * xa).head(x.size());
  }
  /// E [x; 1] without the last entry: x propagated by an augmented exponential E.
  static VectorXd apply(const MatrixXd& E, const VectorXd& x) {
    VectorXd xa(x.size() + 1);
    xa << x, 1.0;
    return (E * xa).head(x.size());
  }
  VectorXd propagate(const VectorXd& x, const std::vector<int>& side, double tau) {
    const Index n = A_.rows();
    VectorXd xa(n + 1);
    xa << x, 1.0;
    return ((augmented(side) * tau).exp() * xa).head(n);
  }
  MatrixXd augmented(const std::vector<int>& side) const {
    const Index n = A_.rows();
    MatrixXd M = MatrixXd::Zero(n + 1, n + 1);
    M.topLeftCorner(n, n) = A_;
    for (std::size_t c = 0; c < ch_.size(); ++c) {
      if (side[c] == 0) continue;
      for (const auto& [r, b] : ch_[c].input) {
        for (const auto& [j, g] : ch_[c].gain) M(r, j) -= b * g;
        M(r, n) += b * side[c] * ch_[c].limit;
      }
    }
    return M;
  }

  MatrixXd A_;
  std::map<std::vector<int>, MatrixXd> cache_;
  std::vector<SaturationChannel> ch_;
};

TEST(Saturation, PaperLoopMatchesAnIndependentPiecewiseIntegration) {
  const Scenario scenario = paper_scenario();
  SimulationOptions o = SimulationOptions::from_settings(scenario.simulation);
  o.t_end = 2.0;
  o.dt = 0.25;
  const PreparedSimulation prepared = prepare_simulation(scenario, o);
  const std::vector<double> limits(scenario.drones.size(), 50.0);
  SaturatedLinearSystem sys = saturated_system(prepared.system, prepared.certificate->design, limits, AntiWindup::none);
  std::size_t kinks = 0;
  sys.on_kink = [&](double, std::size_t, int) { ++kinks; };
  CvodeOptions c;
  c.rtol = 1e-12;
  c.atol = 1e-12;
  const std::vector<double> times = output_times(o.t_end, o.dt);
  std::vector<VectorXd> run;
  make_saturated_cvode_integrator(sys, c)->integrate(prepared.system.initial_state(), times,
                                                     [&](std::size_t, double, const Eigen::Ref<const VectorXd>& x) {
                                                       run.emplace_back(x);
                                                       return true;
                                                     });
  PiecewiseExact reference(sys);
  const std::vector<VectorXd> ref = reference.run(prepared.system.initial_state(), times, 0.05);
  ASSERT_EQ(run.size(), ref.size());
  double diff = 0.0, norm = 0.0;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    diff = std::max(diff, (run[k] - ref[k]).lpNorm<Eigen::Infinity>());
    norm = std::max(norm, ref[k].lpNorm<Eigen::Infinity>());
  }
  EXPECT_GT(kinks, 0u);  // the case saturates (the paper's run asks for ~1472 m/s^2)
  EXPECT_EQ(static_cast<int>(kinks), reference.kinks);
  // The contract's relative error; the issue asks < 1e-7 (CVODE at rtol 1e-12 reaches ~1e-10).
  EXPECT_LT(diff / norm, 1e-7) << "kinks " << kinks;
  RecordProperty("kinks", static_cast<int>(kinks));
  RecordProperty("relative_error", std::to_string(diff / norm));
}

/// The CSV bytes of a run.
std::string csv_of(const Scenario& scenario, SimulationOptions o, const std::string& name) {
  test::TempFile file(name);
  o.csv_path = file.path();
  simulate(scenario, o);
  return test::slurp(file.path());
}

TEST(Saturation, InfiniteLimitIsTheUnlimitedRunBitForBit) {
  const Scenario scenario = paper_scenario();
  SimulationOptions o = SimulationOptions::from_settings(scenario.simulation);
  o.t_end = 3.0;
  const std::string plain = csv_of(scenario, o, "sat-plain.csv");
  o.u_max = ranges::kInfinity;
  EXPECT_EQ(csv_of(scenario, o, "sat-inf.csv"), plain);
  Scenario with_block = scenario;  // the file's inf (and a per-drone inf) too
  with_block.limits.u_max = ranges::kInfinity;
  with_block.drones[0].u_max = ranges::kInfinity;
  o.u_max.reset();
  EXPECT_EQ(csv_of(with_block, o, "sat-file-inf.csv"), plain);
  o.sample_period = 0.01;
  const std::string sampled = csv_of(scenario, o, "sat-sampled.csv");
  o.u_max = ranges::kInfinity;
  EXPECT_EQ(csv_of(scenario, o, "sat-sampled-inf.csv"), sampled);
}

TEST(Saturation, SummaryMetricsAndTheSampledClip) {
  const Scenario scenario = paper_scenario();
  SimulationOptions o = SimulationOptions::from_settings(scenario.simulation);
  o.t_end = 5.0;
  o.u_max = 50.0;
  const SimulationSummary s = simulate(scenario, o);
  EXPECT_EQ(s.integrator, "cvode-bdf-saturated");
  ASSERT_EQ(s.input_limits.size(), 4u);
  EXPECT_GT(s.metrics.saturated_fraction, 0.0);
  EXPECT_LE(s.metrics.saturated_fraction, 1.0);
  ASSERT_TRUE(s.last_saturation_time.has_value());
  EXPECT_GT(s.stats.restarts, 0);
  // The sampled law clips the held input: its applied input never exceeds the limit, and the run
  // differs from the unlimited sampled one.
  o.sample_period = 0.01;
  MemorySink sink;
  SimulationOptions so = o;
  const SimulationSummary sampled = simulate(scenario, prepare_simulation(scenario, so), so, sink);
  EXPECT_EQ(sampled.integrator, "sampled-cvode-bdf");
  EXPECT_GT(sampled.metrics.saturated_fraction, 0.0);
  so.u_max.reset();
  const SimulationSummary free_run = simulate(scenario, so);
  EXPECT_NE(sampled.final_error, free_run.final_error);
  EXPECT_EQ(free_run.metrics.saturated_fraction, 0.0);
  EXPECT_TRUE(free_run.input_limits.empty());
}

/// `run` throws a UsageError (exit 2) whose message contains `words`.
template <class Run>
void expect_usage_error(Run run, const std::string& words) {
  try {
    run();
    ADD_FAILURE() << "no UsageError; expected one containing '" << words << "'";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

// `--method auto` now takes the exact (structured) propagator up to 300 states: the paper
// scenario (144 states) must still run the saturated CVODE loop when a limit is given, and
// the sampled law must still take CVODE, not the exact sampled transition.
TEST(Saturation, AutoNeverTakesAnExactPropagatorForASaturatedLoop) {
  const Scenario scenario = paper_scenario();
  SimulationOptions o = SimulationOptions::from_settings(scenario.simulation);
  o.t_end = 1.0;
  o.method = SimulationMethod::automatic;
  EXPECT_EQ(simulate(scenario, o).integrator, "expm");  // the linear loop: exact under auto
  o.u_max = 50.0;
  EXPECT_EQ(simulate(scenario, o).integrator, "cvode-bdf-saturated");
  o.sample_period = 0.01;
  EXPECT_EQ(simulate(scenario, o).integrator, "sampled-cvode-bdf");
  o.u_max.reset();
  EXPECT_EQ(simulate(scenario, o).integrator, "sampled-exact");
}

// Limits were not built with switching topologies: refused (exit 2), never silently run
// without the limit. With lossy links and noise they run (the exact sampled propagator clips
// the held input: tests/sampled_saturation_test.cpp).
TEST(Saturation, RefusedWithSwitchingRunWithLinksAndNoise) {
  using nlohmann::json;
  json j = json::parse(test::slurp(test::source_path("data/scenarios/paper-sec4.json")), nullptr, true, true);
  j["switching"] = {{"graphs", json::array({{{"name", "only"}, {"edges", j["edges"]}}})},
                    {"schedule", json::array({{{"t", 0}, {"graph", "only"}}})}};
  j.erase("edges");
  const Scenario switched = parse_scenario(j.dump(), "switched.json");
  SimulationOptions o = SimulationOptions::from_settings(switched.simulation);
  o.t_end = 1.0;
  EXPECT_NO_THROW(simulate(switched, o));
  o.u_max = 50.0;
  expect_usage_error([&] { simulate(switched, o); }, "switching topology");
  j["limits"] = {{"u_max", 50.0}};  // the file's limit alike
  const Scenario switched_limited = parse_scenario(j.dump(), "switched.json");
  o.u_max.reset();
  expect_usage_error([&] { simulate(switched_limited, o); }, "switching topology");

  const Scenario scenario = paper_scenario();
  SimulationOptions p = SimulationOptions::from_settings(scenario.simulation);
  p.t_end = 1.0;
  p.sample_period = 0.01;
  p.u_max = 50.0;
  p.links = LinkSettings{};
  p.links->loss = 0.1;
  EXPECT_EQ(simulate(scenario, p).integrator, "sampled-exact-links");
  p.links.reset();
  p.noise = NoiseSettings{};
  p.noise->sigma_p = 0.01;
  EXPECT_GT(simulate(scenario, p).metrics.saturated_fraction, 0.0);
  p.u_max = ranges::kInfinity;  // no limit: the noisy run
  EXPECT_NO_THROW(simulate(scenario, p));
}

TEST(Saturation, CliRunsALimitWithLinksOrNoise) {
  for (const char* extra : {"--loss 0.1", "--noise-p 0.01", "--noise-p 0.01 --method expm --anti-windup observer"}) {
    const auto r = test::run_cli(std::string("simulate --t-end 1 --sample-period 0.01 --u-max 50 ") + extra);
    EXPECT_EQ(r.exit_code, 0) << extra << ": " << r.err;
    EXPECT_NE(r.out.find("actuator limit: u_max 50 m/s^2"), std::string::npos) << r.out;
  }
  // The CVODE sampled integrator does not run links / noise, limited or not.
  const auto bdf = test::run_cli("simulate --t-end 1 --sample-period 0.01 --u-max 50 --noise-p 0.01 --method bdf");
  EXPECT_EQ(bdf.exit_code, 2) << bdf.err;
}

TEST(Saturation, SampledClipMatchesAHandPropagation) {
  // One period by hand: the clipped held input is a constant forcing of the flow, so the
  // sampled-CVODE state after one period equals expm of the augmented hold generator applied
  // to the sample, the discrete states then updated by the unclipped law's map.
  const Scenario scenario = paper_scenario();
  SimulationOptions o = SimulationOptions::from_settings(scenario.simulation);
  const double T = 0.01;
  o.sample_period = T;
  const PreparedSimulation prepared = prepare_simulation(scenario, o);
  const ClosedLoopSystem& system = prepared.system;
  SampledLinearSystem sampled = sampled_system(scenario, prepared.certificate->design, system, T);
  const std::vector<double> limits(scenario.drones.size(), 5.0);
  sampled.saturation = saturation_channels(system, prepared.certificate->design, limits, AntiWindup::none);
  // A state with a large z, so that the held input clips.
  VectorXd x0 = system.initial_state();
  x0.segment(system.layout().drones[1].z, 6).setConstant(100.0);
  const MatrixXd H(sampled.hold);
  const Index n = H.rows();
  MatrixXd M = MatrixXd::Zero(n + 1, n + 1);
  M.topLeftCorner(n, n) = H;
  int clipped = 0;
  for (const SaturationChannel& c : sampled.saturation) {
    double u = 0.0;
    for (const auto& [j, g] : c.gain) u += g * x0(j);
    const double s = std::max(-c.limit, std::min(c.limit, u));
    if (s != u) ++clipped;
    for (const auto& [r, b] : c.input) M(r, n) += b * (s - u);
  }
  ASSERT_GT(clipped, 0);
  VectorXd xa(n + 1);
  xa << x0, 1.0;
  VectorXd expected = ((M * T).exp() * xa).head(n);
  const VectorXd d = sampled.update * x0;
  for (std::size_t i = 0; i < sampled.discrete.size(); ++i) expected(sampled.discrete[i]) = d(static_cast<Index>(i));
  CvodeOptions c;
  c.rtol = 1e-12;
  c.atol = 1e-12;
  VectorXd got;
  make_sampled_cvode_integrator(sampled, c)->integrate(x0, {0.0, T}, [&](std::size_t k, double, const Eigen::Ref<const VectorXd>& x) {
    if (k == 1) got = x;
    return true;
  });
  // rtol 1e-12 over one period of a state of norm ~350: 1e-9 relative is a wide margin.
  EXPECT_LT((got - expected).lpNorm<Eigen::Infinity>() / expected.lpNorm<Eigen::Infinity>(), 1e-9);
}

TEST(Saturation, RefusesWhatNeedsTheLinearLoop) {
  const Scenario scenario = paper_scenario();
  SimulationOptions o = SimulationOptions::from_settings(scenario.simulation);
  o.u_max = 50.0;
  SimulationOptions e = o;
  e.coords = Coordinates::error;
  EXPECT_THROW(prepare_simulation(scenario, e), UsageError);
  e = o;
  e.method = SimulationMethod::expm;
  EXPECT_THROW(prepare_simulation(scenario, e), UsageError);
  e = o;
  e.verify = true;
  EXPECT_THROW(prepare_simulation(scenario, e), UsageError);
  e = o;
  e.u_max = 0.0;
  EXPECT_THROW(prepare_simulation(scenario, e), UsageError);
  e = o;  // the sampled law without links / noise: the exact propagator is linear only
  e.sample_period = 0.01;
  e.method = SimulationMethod::expm;
  EXPECT_THROW(prepare_simulation(scenario, e), UsageError);
  e = o;  // the sampled observer scheme exists (loop/sampled_saturation.hpp)
  e.anti_windup = AntiWindup::observer;
  e.sample_period = 0.01;
  EXPECT_NO_THROW(prepare_simulation(scenario, e));
}

TEST(Saturation, ScenarioFieldsAndOptions) {
  std::string text = std::string(embedded_paper_scenario());
  const auto pos = text.rfind('}');
  std::string with = text.substr(0, pos) + ", \"limits\": {\"u_max\": 20, \"anti_windup\": \"observer\"}}";
  const Scenario s = parse_scenario(with);
  EXPECT_EQ(s.limits.u_max, 20.0);
  EXPECT_EQ(s.limits.anti_windup, AntiWindup::observer);
  EXPECT_EQ(drone_input_limits(s), std::vector<double>(4, 20.0));
  EXPECT_EQ(drone_input_limits(s, 7.0), std::vector<double>(4, 7.0));
  const Scenario off = parse_scenario(text.substr(0, pos) + ", \"limits\": {\"u_max\": \"inf\"}}");
  EXPECT_FALSE(any_input_limit(drone_input_limits(off)));
  try {
    parse_scenario(text.substr(0, pos) + ", \"limits\": {\"u_max\": -1}}");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("limits.u_max"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_scenario(text.substr(0, pos) + ", \"limits\": {\"anti_windup\": \"magic\"}}"), ScenarioError);

  const test::CommandResult bad = test::run_cli("simulate --u-max 50 --coords error --t-end 1");
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("nonlinear"), std::string::npos) << bad.err;
  const test::CommandResult expm = test::run_cli("simulate --u-max 50 --method expm --t-end 1");
  EXPECT_EQ(expm.exit_code, 2) << expm.err;
  const test::CommandResult neg = test::run_cli("simulate --u-max -3 --t-end 1");
  EXPECT_EQ(neg.exit_code, 2) << neg.err;
  const test::CommandResult ok = test::run_cli("simulate --u-max 50 --t-end 2");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("actuator limit: u_max 50 m/s^2 per axis, anti-windup none; saturated fraction"), std::string::npos)
      << ok.out;
  const test::CommandResult inf = test::run_cli("simulate --u-max inf --t-end 2");
  EXPECT_EQ(inf.exit_code, 0) << inf.err;
  EXPECT_EQ(inf.out.find("actuator limit"), std::string::npos);
}

}  // namespace
}  // namespace formpursuit

namespace formpursuit {
namespace {

TEST(AntiWindup, GainPlacesTheControllerPolesPerAxis) {
  const Scenario scenario = paper_scenario();
  const NetworkCertificate cert = certify_network(scenario);
  const DroneDesign& d = cert.design.drones[2];
  const Eigen::MatrixXd Lambda = anti_windup_gain(d);
  const Eigen::Index m = (d.Gc.rows() - 6) / 3;
  for (Eigen::Index a = 0; a < 3; ++a) {
    // The closed controller Gc - Lambda K restricted to axis a has the axis's controller poles.
    std::vector<Eigen::Index> idx{a, 3 + a};
    for (Eigen::Index j = 0; j < m; ++j) idx.push_back(6 + a * m + j);
    const Eigen::MatrixXd closed = d.Gc(idx, idx) - Lambda(idx, Eigen::seqN(a, 1)) * d.K(Eigen::seqN(a, 1), idx);
    Eigen::VectorXcd eig = closed.eigenvalues();
    std::vector<double> got, want;
    for (Eigen::Index k = 0; k < eig.size(); ++k) got.push_back(eig(k).real());
    for (const auto& p : d.controller_poles[static_cast<std::size_t>(a)]) want.push_back(p.real());
    std::sort(got.begin(), got.end());
    std::sort(want.begin(), want.end());
    ASSERT_EQ(got.size(), want.size());
    // Distinct real poles 0.1 apart, placed by Ackermann on a 6-state axis: 1e-6 is generous.
    for (std::size_t k = 0; k < got.size(); ++k) EXPECT_NEAR(got[k], want[k], 1e-6) << a << " " << k;
    // No coupling to the other axes' states.
    for (Eigen::Index j = 0; j < Lambda.rows(); ++j)
      if (std::find(idx.begin(), idx.end(), j) == idx.end()) {
        EXPECT_EQ(Lambda(j, a), 0.0);
      }
  }
}

TEST(AntiWindup, UnsaturatedItIsTheLaw) {
  // A limit the run never reaches (peak |u| 1472 m/s^2): the scheme's term never acts, and the
  // run is the unlimited one. Not bit for bit: the scheme's Lambda K entries widen the KLU
  // pattern (explicit zeros while unsaturated), which changes the factorisation's rounding;
  // both runs are within rtol 1e-10 of the same solution, so 1e-7 relative is a wide margin.
  const Scenario scenario = paper_scenario();
  SimulationOptions o = SimulationOptions::from_settings(scenario.simulation);
  o.t_end = 3.0;
  MemorySink free_sink, aw_sink;
  simulate(scenario, prepare_simulation(scenario, o), o, free_sink);
  o.u_max = 1e4;
  o.anti_windup = AntiWindup::observer;
  const SimulationSummary s = simulate(scenario, prepare_simulation(scenario, o), o, aw_sink);
  EXPECT_EQ(s.metrics.saturated_fraction, 0.0);
  EXPECT_FALSE(s.last_saturation_time.has_value());
  const Eigen::MatrixXd a = free_sink.values(), b = aw_sink.values();
  ASSERT_EQ(a.rows(), b.rows());
  EXPECT_LT((a - b).lpNorm<Eigen::Infinity>() / a.lpNorm<Eigen::Infinity>(), 1e-7);
}

TEST(AntiWindup, PaperScenarioConvergesWithItAndWindsUpWithout) {
  // u_max = 300 m/s^2 exceeds what tracking needs (max_i |p_ri'' + k_i p_ri'| = 226 m/s^2 per
  // axis, docs/flight-loop.md section 3) but not the 1472 m/s^2 of the transient.
  const Scenario scenario = paper_scenario();
  SimulationOptions o = SimulationOptions::from_settings(scenario.simulation);
  o.u_max = 300.0;
  const SimulationSummary wound = simulate(scenario, o);
  o.anti_windup = AntiWindup::observer;
  const SimulationSummary held = simulate(scenario, o);
  EXPECT_GT(wound.final_error, 100.0);   // measured 1548 m
  EXPECT_LT(held.final_error, 1e-5);     // measured 3.3e-7 m: the linear loop's own decay
  ASSERT_TRUE(held.last_saturation_time.has_value());
  EXPECT_LT(*held.last_saturation_time, 10.0);  // measured 3.35 s
  EXPECT_EQ(held.anti_windup, AntiWindup::observer);
}

}  // namespace
}  // namespace formpursuit
