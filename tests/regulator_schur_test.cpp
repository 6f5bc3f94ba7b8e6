// The regulator equations by the real Schur Bartels-Stewart solve (SylvesterMethod::schur, the
// default since issue 15 item 5 step 3) against the complex Schur solve it replaced
// (SylvesterMethod::complex_schur): the same solution to the equations' conditioning, a
// residual as small, the same eigenvalues of Abar_ci(w_i) bit for bit (certify_drone takes them
// from the same real Schur form), and every verdict unchanged.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/design/lag.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/model/lag.hpp"
#include "formpursuit/numerics/sylvester.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;

bool regsolve_same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

/// The design points the tests walk: the paper scenario at its own w_i, at the Monte-Carlo
/// test data's range (w in [0.3, 0.7]: tests/data/batch), at the sweep's (w_3 in [0.2, 0.8]),
/// at w outside W_i (-1.5, 6) and with an inner-loop lag; the shipped 6-drone swarm; generated
/// swarms of 12 and 30 drones.
struct RegsolvePoint {
  Scenario scenario;
  NetworkDesign design;
};

std::vector<RegsolvePoint> regsolve_points() {
  std::vector<Scenario> bases{paper_scenario(), test::load_data_scenario("swarm-6.json")};
  for (int n : {12, 30}) {
    GenerateOptions g;
    g.drones = n;
    g.seers = 2;
    g.seed = static_cast<std::uint64_t>(n);
    bases.push_back(generate_scenario(g));
  }
  std::vector<RegsolvePoint> out;
  for (const Scenario& base : bases) {
    const NetworkDesign design = design_network(base);
    out.push_back({base, design});
    for (double w : {0.3, 0.5, 0.7, 0.2, 0.8, -1.5, 6.0}) {
      Scenario v = base;
      for (Drone& d : v.drones) d.w = w;
      out.push_back({v, design});
    }
    out.push_back({with_lag(base, 0.05), design});
  }
  return out;
}

/// ||M||_F relative to ||ref||_F (absolute when ref is 0).
double regsolve_relative(const MatrixXd& M, const MatrixXd& ref) { return M.norm() / std::max(1.0, ref.norm()); }

// A known solution is recovered with real and complex eigenvalues on both sides (2 x 2 blocks
// in T and W, a Jordan block in U as the target's exosystem has) and non-square shapes.
TEST(RegulatorSchur, RealSchurRecoversAKnownSolution) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Index n : {1, 2, 5, 24, 33})
    for (Index d : {1, 2, 3, 7}) {
      MatrixXd A(n, n), U = MatrixXd::Zero(d, d), S(n, d);
      // Entries of size 1 / sqrt(n): the spectral radius of the random part is about
      // 1 / sqrt(3) (circular law), so sigma(A) lies near Re = -3, well apart from sigma(U).
      for (Index k = 0; k < A.size(); ++k) A.data()[k] = u(rng) / std::sqrt(static_cast<double>(n));
      A.diagonal().array() -= 3.0;
      for (Index k = 0; k + 1 < d; ++k) U(k, k + 1) = 1.0;  // a nilpotent Jordan block ...
      if (d >= 3) U(d - 2, d - 1) = 2.0, U(d - 1, d - 2) = -2.0;  // ... and a rotation +-2i
      for (Index k = 0; k < S.size(); ++k) S.data()[k] = u(rng);
      const MatrixXd R = A * S - S * U;
      const SylvesterSolution sol = solve_sylvester(A, U, R);
      // Backward stable solve: error ~ eps ||A|| ||S|| / sep with ||A|| ~ 3 sqrt(n) and sep ~ 2:
      // ~1e-14 at n = 33; 1e-12 leaves a factor ~100.
      EXPECT_LT((sol.S - S).norm() / S.norm(), 1e-12) << n << " x " << d;
      EXPECT_GT(sol.separation, 1.0);
      EXPECT_LT(sol.residual, 1e-12 * std::max(1.0, R.norm()));
      EXPECT_EQ(sol.eigenvalues_A.size(), static_cast<std::size_t>(n));
      const SylvesterSolution ref = solve_sylvester(A, U, R, SylvesterMethod::complex_schur);
      EXPECT_NEAR(sol.separation, ref.separation, 1e-12 * ref.separation);
      EXPECT_TRUE(ref.eigenvalues_A.empty());
    }
}

// The real Schur form's eigenvalues are EigenSolver's, bit for bit (what lets certify_drone
// take them from the regulator solve): random matrices with real and complex pairs and the
// Abar_ci(w) of the design points.
TEST(RegulatorSchur, EigenvaluesAreEigenSolversBitForBit) {
  std::vector<MatrixXd> matrices;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Index n : {1, 2, 3, 8, 24}) {
    MatrixXd A(n, n);
    for (Index k = 0; k < A.size(); ++k) A.data()[k] = u(rng);
    matrices.push_back(A);
  }
  for (const RegsolvePoint& p : regsolve_points())
    for (std::size_t i = 0; i < p.scenario.drones.size(); i += 5)
      matrices.push_back(Abar_c_lag(p.design.drones[i], p.scenario.drones[i].k_nominal, p.scenario.drones[i].w,
                                    drone_lag(p.scenario, i)));
  for (const MatrixXd& A : matrices) {
    std::vector<std::complex<double>> mine = solve_sylvester(A, MatrixXd::Zero(1, 1), MatrixXd::Zero(A.rows(), 1)).eigenvalues_A;
    ASSERT_EQ(mine.size(), static_cast<std::size_t>(A.rows()));
    sort_eigenvalues(mine);
    const std::vector<std::complex<double>> ref = sorted_eigenvalues(A);
    for (std::size_t k = 0; k < ref.size(); ++k) {
      EXPECT_TRUE(regsolve_same_bits(mine[k].real(), ref[k].real())) << A.rows() << ' ' << k;
      EXPECT_TRUE(regsolve_same_bits(mine[k].imag(), ref[k].imag())) << A.rows() << ' ' << k;
    }
  }
}

// On every drone of every design point: the real and the complex Schur solutions of the
// regulator equations agree to the equations' conditioning, both residuals are at rounding
// level, and every verdict (solvable, the residual and output-residual checks) is the same.
//
// Tolerances: both solvers are backward stable (their residuals, checked here, are at rounding
// level: measured <= 3.2e-12 ||R||), so the two solutions differ by rounding amplified by the
// equations' conditioning. Measured over these 468 drones: at most 1.8e-11 relative to ||S||
// (REGSOLVE_MAX_DIFFERENCE, printed below); 1e-10 leaves a factor ~5 for other compilers' and
// LAPACKs' rounding, and is 7 orders of magnitude below what would move a reported verdict.
// The residual bound 1e-11 ||R|| leaves a factor ~4 over the measured 2.7e-12 (against the
// verdict's tolerance 1e-9 max(1, ||Gin||)).
TEST(RegulatorSchur, AgreesWithTheComplexSchurSolveAndKeepsEveryVerdict) {
  double worst_difference = 0.0, worst_residual = 0.0, worst_complex_residual = 0.0;
  std::size_t drones = 0;
  for (const RegsolvePoint& p : regsolve_points())
    for (std::size_t i = 0; i < p.scenario.drones.size(); ++i) {
      const DroneDesign& dd = p.design.drones[i];
      const Drone& d = p.scenario.drones[i];
      const double tau = drone_lag(p.scenario, i);
      const RegulatorSolution real = solve_regulator(dd, d.k_nominal, d.w, tau);
      const RegulatorSolution complex = solve_regulator(dd, d.k_nominal, d.w, tau, SylvesterMethod::complex_schur);
      ASSERT_EQ(real.solvable, complex.solvable);
      MatrixXd Sr(real.X.rows() + real.Z.rows() + real.Xa.rows(), real.X.cols()), Sc(Sr.rows(), Sr.cols());
      Sr << real.X, real.Z, real.Xa;
      Sc << complex.X, complex.Z, complex.Xa;
      const double difference = regsolve_relative(Sr - Sc, Sc);
      worst_difference = std::max(worst_difference, difference);
      EXPECT_LT(difference, 1e-10) << "drone " << d.id;
      const double rhs = std::max(1.0, (dd.Gin * dd.leader.Pi_i).norm());
      worst_residual = std::max(worst_residual, real.residual / rhs);
      worst_complex_residual = std::max(worst_complex_residual, complex.residual / rhs);
      EXPECT_LT(real.residual, 1e-11 * rhs);
      const double tolerance = kNominalResidualTolerance * std::max(1.0, dd.Gin.norm());
      EXPECT_EQ(real.solvable && real.residual < tolerance, complex.solvable && complex.residual < tolerance);
      EXPECT_EQ(real.output_residual < kNominalResidualTolerance, complex.output_residual < kNominalResidualTolerance);
      EXPECT_NEAR(real.output_residual, complex.output_residual, 1e-10 * std::max(1.0, Sc.norm()));
      ++drones;
    }
  std::cout << "REGSOLVE_MAX_DIFFERENCE " << worst_difference << " over " << drones
            << " drones; worst relative residual real " << worst_residual << ", complex " << worst_complex_residual << '\n';
}

// The network verdicts (certified, robust, the failure list) of the paper scenario, the
// shipped swarm and the uncertified test scenario are those of the complex Schur method: its
// checks are recomputed per drone with the complex solve and compared.
TEST(RegulatorSchur, NetworkVerdictsAreUnchanged) {
  std::vector<Scenario> scenarios{paper_scenario(), test::load_data_scenario("swarm-6.json"),
                                  load_scenario(test::uncertified_scenario_path())};
  for (const Scenario& s : scenarios) {
    const NetworkCertificate c = certify_network(s, 1);
    NetworkCertificate ref = c;
    for (std::size_t i = 0; i < s.drones.size(); ++i)
      ref.drones[i].regulator = solve_regulator(c.design.drones[i], s.drones[i].k_nominal, s.drones[i].w,
                                                drone_lag(s, i), SylvesterMethod::complex_schur);
    EXPECT_EQ(c.certified(), ref.certified());
    EXPECT_EQ(c.all_robust(), ref.all_robust());
    EXPECT_EQ(c.nominal_failures().size(), ref.nominal_failures().size());
  }
}

// Degenerate sizes: no unknowns (d = 0) and an empty A.
TEST(RegulatorSchur, EmptySystems) {
  const MatrixXd A = (MatrixXd(2, 2) << -1.0, 2.0, -2.0, -1.0).finished();
  const SylvesterSolution none = solve_sylvester(A, MatrixXd(0, 0), MatrixXd(2, 0));
  EXPECT_EQ(none.S.rows(), 2);
  EXPECT_EQ(none.S.cols(), 0);
  EXPECT_EQ(none.eigenvalues_A.size(), 2u);
  const SylvesterSolution empty = solve_sylvester(MatrixXd(0, 0), A, MatrixXd(0, 2));
  EXPECT_EQ(empty.S.rows(), 0);
  EXPECT_EQ(empty.S.cols(), 2);
}

}  // namespace
}  // namespace formpursuit
