// Robustness sets W_i: the per-axis decomposition, the fast abscissa, the exact crossing
// method against dense grids, endpoint polishing, a thin window a grid misses, and the
// network abscissa of sweeps.

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/design/closed_loop.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/certify/robustness.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;

double dense_abscissa(const Eigen::MatrixXd& M) { return spectral_abscissa(sorted_eigenvalues(M)); }

// One shared model of the paper scenario (the design takes a few milliseconds).
const NetworkModel& paper_model() {
  static const NetworkModel model = prepare_network_model(paper_scenario());
  return model;
}

const std::vector<RobustnessSet>& paper_sets() {
  static const std::vector<RobustnessSet> sets = [] {
    std::vector<RobustnessSet> s;
    for (const auto& ev : paper_model().drones) s.push_back(robustness_set(ev));
    return s;
  }();
  return sets;
}

// Matches every eigenvalue of `a` with a distinct nearest one of `b`; returns the largest
// distance relative to max(1, |lambda|).
double spectrum_distance(std::vector<Complex> a, std::vector<Complex> b) {
  if (a.size() != b.size()) return INFINITY;
  double worst = 0.0;
  for (const Complex& l : a) {
    auto best = std::min_element(b.begin(), b.end(), [&](Complex x, Complex y) { return std::abs(x - l) < std::abs(y - l); });
    worst = std::max(worst, std::abs(*best - l) / std::max(1.0, std::abs(l)));
    b.erase(best);
  }
  return worst;
}

TEST(Robustness, AxisBlocksPartitionTheStateAndTheirSpectraUnionIsTheFullSpectrum) {
  const NetworkModel& model = paper_model();
  for (std::size_t i = 0; i < model.size(); ++i) {
    const DroneDesign& d = model.design.drones[i];
    const auto blocks = drone_axis_blocks(d, model.scenario.drones[i].k_nominal);
    ASSERT_EQ(blocks.size(), 3u) << "the paper design must decouple into x, y, z";
    std::vector<Eigen::Index> all;
    for (int a = 0; a < 3; ++a) {
      const auto idx = axis_indices(d.imodel.m, a);
      all.insert(all.end(), idx.begin(), idx.end());
    }
    std::sort(all.begin(), all.end());
    for (std::size_t k = 0; k < all.size(); ++k) ASSERT_EQ(all[k], static_cast<Eigen::Index>(k));
    for (double w : {0.0, 0.5, -1.3, 3.0, 40.0}) {
      const Eigen::MatrixXd full = Abar_c(d, model.scenario.drones[i].k_nominal, w);
      std::vector<Complex> from_blocks;
      for (const auto& b : blocks) {
        const auto e = sorted_eigenvalues(b.at(w));
        from_blocks.insert(from_blocks.end(), e.begin(), e.end());
      }
      // Eigenvalues of these non-normal matrices are computed to ~1e-12 from either matrix;
      // 1e-8 leaves room for their conditioning without hiding a wrong block (O(1) errors).
      EXPECT_LT(spectrum_distance(sorted_eigenvalues(full), from_blocks), 1e-8) << "drone " << i << " w " << w;
      EXPECT_LT(spectrum_distance(sorted_eigenvalues(full), model.drones[i].eigenvalues(w)), 1e-8);
    }
  }
}

TEST(Robustness, FastAbscissaAgreesWithEigenOnDroneBlocksAndRandomRankOneFamilies) {
  const NetworkModel& model = paper_model();
  for (std::size_t i = 0; i < model.size(); ++i) {
    const DroneDesign& d = model.design.drones[i];
    for (double w = -5.0; w <= 8.0; w += 0.37) {
      const double full = dense_abscissa(Abar_c(d, model.scenario.drones[i].k_nominal, w));
      // Both are backward-stable eigenvalue computations of similar matrices (||A|| ~ 60).
      EXPECT_NEAR(model.drones[i].abscissa(w), full, 1e-10) << "drone " << i << " w " << w;
    }
  }
  std::mt19937 rng(7);
  std::normal_distribution<double> g;  // test data only: the values need not be portable
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 1 + trial % 12;
    Eigen::MatrixXd A0(n, n), u(n, 1), v(1, n);
    for (int r = 0; r < n; ++r) {
      u(r, 0) = g(rng), v(0, r) = g(rng);
      for (int c = 0; c < n; ++c) A0(r, c) = g(rng);
    }
    const AffineFamily f{A0, u * v};
    const AbscissaEvaluator ev({f});
    for (double w : {-3.0, -0.5, 0.0, 0.25, 2.0, 10.0})
      EXPECT_NEAR(ev.abscissa(w), dense_abscissa(f.at(w)), 1e-9 * (1.0 + std::abs(w))) << "n " << n << " w " << w;
  }
}

TEST(Robustness, CrossingsIncludeRealZeroAndImaginaryPairCrossings) {
  // [[w - 2]] crosses at w = 2 through 0; [[w, 1], [-1, w]] (eigenvalues w +- j) at w = 0 as a pair.
  const auto real = imaginary_axis_crossings(AffineFamily{Eigen::MatrixXd::Constant(1, 1, -2.0), Eigen::MatrixXd::Identity(1, 1)});
  ASSERT_FALSE(real.empty());
  EXPECT_NEAR(real.front(), 2.0, 1e-14);
  const Eigen::Matrix2d A0{{0.0, 1.0}, {-1.0, 0.0}};
  const auto pair = imaginary_axis_crossings(AffineFamily{A0, Eigen::MatrixXd::Identity(2, 2)});
  EXPECT_TRUE(std::any_of(pair.begin(), pair.end(), [](double w) { return std::abs(w) < 1e-14; }));
}

TEST(Robustness, PaperSetsAgreeWithADenseGridEverywhereExceptWithin1e9OfEndpoints) {
  const NetworkModel& model = paper_model();
  const auto& sets = paper_sets();
  for (std::size_t i = 0; i < model.size(); ++i) {
    const RobustnessSet& set = sets[i];
    ASSERT_FALSE(set.intervals.empty()) << "drone " << i;
    EXPECT_TRUE(set.contains(model.scenario.drones[i].w)) << "the paper's w_i = 0.5 must be robust";
    auto near_endpoint = [&](double w) {
      for (const auto& iv : set.intervals)
        if (std::abs(w - iv.lo) <= 1e-9 || std::abs(w - iv.hi) <= 1e-9) return true;
      return false;
    };
    // The whole range coarsely, and finely where the paper's intervals end.
    std::vector<double> grid;
    for (int k = 0; k <= 4000; ++k) grid.push_back(-100.0 + 0.05 * k);
    for (int k = 0; k <= 9000; ++k) grid.push_back(-3.0 + 1e-3 * k);
    for (double w : grid) {
      if (near_endpoint(w)) continue;
      const bool hurwitz = model.drones[i].abscissa(w) < 0.0;
      EXPECT_EQ(hurwitz, set.contains(w)) << "drone " << model.scenario.drones[i].id << " w " << w;
    }
  }
}

TEST(Robustness, PolishedEndpointsAreWhereTheAbscissaChangesSign) {
  const NetworkModel& model = paper_model();
  const auto& sets = paper_sets();
  for (std::size_t i = 0; i < model.size(); ++i)
    for (const auto& iv : sets[i].intervals) {
      const auto& ev = model.drones[i];
      // The endpoints are polished to 1e-10, so 1e-9 to either side is on the known side.
      if (!iv.lo_at_edge) {
        EXPECT_GE(ev.abscissa(iv.lo - 1e-9), 0.0);
        EXPECT_LT(ev.abscissa(iv.lo + 1e-9), 0.0);
      }
      if (!iv.hi_at_edge) {
        EXPECT_LT(ev.abscissa(iv.hi - 1e-9), 0.0);
        EXPECT_GE(ev.abscissa(iv.hi + 1e-9), 0.0);
      }
      EXPECT_GT(iv.margin, 0.0);
      EXPECT_NEAR(-ev.abscissa(iv.w_at_margin), iv.margin, 1e-15);
    }
}

TEST(Robustness, MarginIsAtLeastTheBestOfADenseGrid) {
  const NetworkModel& model = paper_model();
  const auto& sets = paper_sets();
  for (std::size_t i = 0; i < model.size(); ++i)
    for (const auto& iv : sets[i].intervals) {
      double best = 0.0;
      const double lo = std::max(iv.lo, -5.0), hi = std::min(iv.hi, 10.0);
      for (int k = 0; k <= 20000; ++k) best = std::max(best, -model.drones[i].abscissa(lo + (hi - lo) * k / 20000.0));
      // The search refines around its best sample; it must not lose to a 20001-point grid
      // (beyond rounding).
      EXPECT_GE(iv.margin, best - 1e-12) << "drone " << i;
    }
}

// A 2 x 2 family Hurwitz exactly on (w1, w2), w2 - w1 = 1e-6: trace = w - w2, det = w - w1.
AffineFamily thin_window(double w1, double w2) {
  return {Eigen::Matrix2d{{-w2, 1.0}, {w1, 0.0}}, Eigen::Matrix2d{{1.0, 0.0}, {-1.0, 0.0}}};
}

TEST(Robustness, ThinWindowThatACoarseGridMissesIsFound) {
  const double w1 = 0.31234, w2 = w1 + 1e-6;
  // A second block that is always Hurwitz: the union of block cuts must still work.
  const AffineFamily calm{Eigen::Matrix2d{{-1.0, 2.0}, {0.0, -3.0}}, Eigen::Matrix2d::Zero()};
  const AbscissaEvaluator ev({thin_window(w1, w2), calm});
  int grid_hits = 0;
  for (int k = 0; k <= 10000; ++k) grid_hits += ev.abscissa(-100.0 + 0.02 * k) < 0.0;
  EXPECT_EQ(grid_hits, 0) << "the window must be invisible to the 10001-point grid";
  const RobustnessSet set = robustness_set(ev);
  ASSERT_EQ(set.intervals.size(), 1u);
  // Endpoints to the polishing tolerance (1e-10) of the exact window.
  EXPECT_NEAR(set.intervals[0].lo, w1, 1e-10);
  EXPECT_NEAR(set.intervals[0].hi, w2, 1e-10);
  EXPECT_GT(set.intervals[0].margin, 0.0);
  EXPECT_GT(set.intervals[0].w_at_margin, w1);
  EXPECT_LT(set.intervals[0].w_at_margin, w2);
}

TEST(Robustness, TouchingCutDoesNotSplitTheInterval) {
  // [[-1, w], [-w, 0]]: trace -1, det w^2; the abscissa touches 0 at w = 0 only.
  const AbscissaEvaluator ev({{Eigen::Matrix2d{{-1.0, 0.0}, {0.0, 0.0}}, Eigen::Matrix2d{{0.0, 1.0}, {-1.0, 0.0}}}});
  RobustnessOptions o;
  o.w_min = -1.0;
  o.w_max = 1.0;
  const RobustnessSet set = robustness_set(ev, o);
  ASSERT_EQ(set.intervals.size(), 1u);
  EXPECT_TRUE(set.intervals[0].lo_at_edge && set.intervals[0].hi_at_edge);
}

TEST(Robustness, EmptyAndInvalidRanges) {
  const AbscissaEvaluator unstable({{Eigen::MatrixXd::Constant(1, 1, 1.0), Eigen::MatrixXd::Zero(1, 1)}});
  EXPECT_TRUE(robustness_set(unstable).intervals.empty());
  RobustnessOptions bad;
  bad.w_min = 1.0;
  bad.w_max = -1.0;
  EXPECT_THROW(robustness_set(unstable, bad), UsageError);
}

TEST(Robustness, NetworkAbscissaAtTheScenarioEqualsCertifyNetwork) {
  const Scenario s = paper_scenario();
  const NetworkCertificate cert = certify_network(s);
  std::vector<double> w;
  for (const auto& d : s.drones) w.push_back(d.w);
  const NetworkAbscissa a = network_abscissa(paper_model(), w, s.gains.mu_eta, s.gains.mu_theta);
  EXPECT_NEAR(a.network, cert.network_abscissa, 1e-10);  // different eigen-solvers, same matrices
  EXPECT_NEAR(a.theta_error, cert.theta_error_abscissa, 1e-14);
  EXPECT_EQ(a.consensus, cert.consensus_abscissa);
  EXPECT_EQ(paper_model().mu_theta_threshold, cert.mu_theta_threshold);
  EXPECT_TRUE(a.stable());
  // mu_eta = 0 stops the position consensus: abscissa 0, not stable.
  EXPECT_FALSE(network_abscissa(paper_model(), w, 0.0, s.gains.mu_theta).stable());
}

using test::slurp;

TEST(RobustCli, WritesOneRowPerIntervalAndTheCurve) {
  const std::string base = "/tmp/formpursuit-robust-test-" + std::to_string(::getpid());
  const std::string out = base + ".csv", curve = base + "-curve.csv";
  const auto r = test::run_cli("robust --w-min -10 --w-max 10 --out " + out + " --curve " + curve + " --curve-points 11");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("lies INSIDE W_i"), std::string::npos) << r.out;
  const std::string csv = slurp(out);
  EXPECT_EQ(csv.rfind("drone,w_lo,w_hi,margin,w_at_margin\n1,", 0), 0u) << csv;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);  // header + one interval per drone
  const std::string c = slurp(curve);
  EXPECT_EQ(c.rfind("w,abscissa_1,abscissa_2,abscissa_3,abscissa_4\n-10,", 0), 0u) << c;
  EXPECT_EQ(std::count(c.begin(), c.end(), '\n'), 12);
  std::remove(out.c_str());
  std::remove(curve.c_str());
  EXPECT_EQ(test::run_cli("robust --w-min 3 --w-max 1").exit_code, 2);
}

TEST(SweepCli, MuThetaSweepPrintsThresholdAndWritesTheContractCsv) {
  const std::string out = "/tmp/formpursuit-sweep-test-" + std::to_string(::getpid()) + ".csv";
  const auto r = test::run_cli("sweep --param mu_theta --from 0 --to 1 --count 3 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("exact threshold mu_theta > 0 (sufficient bound 1/delta(L1) = 1)"), std::string::npos) << r.out;
  const std::string csv = slurp(out);
  EXPECT_EQ(csv.rfind("value,abscissa_1,abscissa_2,abscissa_3,abscissa_4,network_abscissa,stable\n0,", 0), 0u) << csv;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);
  // mu_theta = 0: J kron I3 alone is not Hurwitz (abscissa 0) -> not stable.
  EXPECT_NE(csv.find(",0,0\n0.5,"), std::string::npos) << csv;
  std::remove(out.c_str());
}

// T = 0 is not a sample period; the others name no parameter.
TEST(SweepCli, RejectsUnknownParametersAndAZeroSamplePeriod) {
  for (const char* p : {"T", "w_9", "k", "w_x"}) {
    const auto r = test::run_cli(std::string("sweep --param ") + p + " --from 0 --to 1 --count 2");
    EXPECT_EQ(r.exit_code, 2) << p << ": " << r.err;
    EXPECT_EQ(r.err.rfind("error: --param", 0), 0u) << r.err;
  }
  EXPECT_EQ(test::run_cli("sweep --param w --from 0 --to 1 --count 0").exit_code, 2);
}

}  // namespace
}  // namespace formpursuit
