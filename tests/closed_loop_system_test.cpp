// Properties of the assembled closed loop: dimensions, the physical matrix against a literal
// evaluation of the protocol equations, the error-coordinate matrix's block-triangular
// structure and spectrum, and the coordinate maps.

#include <gtest/gtest.h>

#include <algorithm>
#include <complex>
#include <random>
#include <sstream>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/design/closed_loop.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/model/exosystem.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Designed {
  Scenario scenario;
  GraphAnalysis graph;
  NetworkDesign design;
  explicit Designed(Scenario s) : scenario(std::move(s)), graph(analyze_graph(scenario)), design(design_network(scenario)) {}
  ClosedLoopSystem system(Coordinates c) const { return ClosedLoopSystem(scenario, graph, design, c); }
};

std::vector<Scenario> test_scenarios() { return {paper_scenario(), test::load_data_scenario("swarm-6.json")}; }

VectorXd random_vector(Index n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  VectorXd v(n);
  for (Index i = 0; i < n; ++i) v(i) = u(gen);
  return v;
}

/// x' of the protocol evaluated literally from model.md section 5 (dense L, drone by drone),
/// independent of the triplet assembly.
VectorXd protocol_derivative(const Designed& s, const StateLayout& lay, const VectorXd& x) {
  const Scenario& sc = s.scenario;
  const std::size_t N = sc.drones.size();
  const MatrixXd L = MatrixXd(s.graph.L);
  const MatrixXd Ups = target_Ups(sc.target.order), Pi = target_Pi(sc.target.order);
  const MatrixXd& F = s.design.riccati.F;
  const VectorXd v0 = x.segment(lay.v0, lay.v0_dim);
  const VectorXd r0 = Pi * v0;
  auto p = [&](std::size_t i) { return VectorXd(x.segment(lay.drones[i].x, 3)); };
  auto eta = [&](std::size_t i) { return VectorXd(x.segment(lay.drones[i].eta, 3)); };
  auto seer = [&](std::size_t i) { return sc.drones[i].sees_target; };
  auto theta = [&](std::size_t i) { return VectorXd(x.segment(lay.drones[i].theta, lay.v0_dim)); };
  auto h = [&](std::size_t i) { return VectorXd(x.segment(lay.drones[i].h, lay.drones[i].h_dim)); };
  auto rf = [&](std::size_t i) {
    return sc.drones[i].formation.order() ? VectorXd(sc.drones[i].formation.phi * h(i)) : VectorXd(VectorXd::Zero(3));
  };
  auto rhat = [&](std::size_t j) { return seer(j) ? VectorXd(eta(j) - (p(j) - r0)) : VectorXd(Pi * theta(j)); };  // eq. 16, 18

  VectorXd dx = VectorXd::Zero(x.size());
  for (std::size_t i = 0; i < N; ++i) {
    const auto& o = lay.drones[i];
    const DroneDesign& dd = s.design.drones[i];
    const VectorXd z = x.segment(o.z, o.z_dim);
    const VectorXd u = dd.K * z;
    dx.segment(o.x, 6) = drone_A(sc.drones[i].k_nominal + sc.drones[i].w) * x.segment(o.x, 6) + drone_B() * u;
    VectorXd eta_sum = VectorXd::Zero(3), r_sum = VectorXd::Zero(3);
    for (std::size_t j = 0; j < N; ++j) {
      const double a = i == j ? 0.0 : -L(Index(i), Index(j));
      if (a == 0.0) continue;
      eta_sum += a * (eta(j) - eta(i) - (p(j) - p(i)));
      r_sum += a * (rhat(j) - rhat(i));
    }
    dx.segment(o.eta, 3) = x.segment(o.x + 3, 3) + sc.gains.mu_eta * eta_sum;  // eq. 10
    VectorXd ehat;
    if (seer(i)) {
      ehat = p(i) - r0 - rf(i);
    } else {
      dx.segment(o.theta, lay.v0_dim) = Ups * theta(i) + sc.gains.mu_theta * F * r_sum;  // eq. 18
      ehat = eta(i) - rhat(i) - rf(i);                                                    // eq. 22
    }
    dx.segment(o.z, o.z_dim) = dd.Gc * z + dd.Gin * ehat;  // eq. 29
    if (o.h_dim) dx.segment(o.h, o.h_dim) = sc.drones[i].formation.Phi * h(i);
  }
  dx.segment(lay.v0, lay.v0_dim) = Ups * v0;
  return dx;
}

TEST(ClosedLoopSystem, PaperDimensionsAre144PhysicalAnd126Error) {
  const Designed s(paper_scenario());
  EXPECT_EQ(s.system(Coordinates::physical).dim(), 144);  // model.md section 7
  EXPECT_EQ(s.system(Coordinates::error).dim(), 126);     // model.md section 6
}

// The assembled A equals the protocol equations written out literally, on random states
// (random so that every block is exercised; 1e-12 relative: only summation order differs).
TEST(ClosedLoopSystem, PhysicalMatrixIsTheProtocol) {
  for (const Scenario& sc : test_scenarios()) {
    const Designed s(sc);
    const ClosedLoopSystem sys = s.system(Coordinates::physical);
    for (unsigned seed : {1u, 2u, 3u}) {
      const VectorXd x = random_vector(sys.dim(), seed);
      const VectorXd expected = protocol_derivative(s, sys.layout(), x);
      const VectorXd got = sys.A() * x;
      EXPECT_LE((got - expected).lpNorm<Eigen::Infinity>(), 1e-12 * std::max(1.0, expected.lpNorm<Eigen::Infinity>()))
          << sc.name << " seed " << seed;
    }
  }
}

// The output maps give e_i(0) = p_i(0) - r0(0) - phi_i h_i(0); paper drone 1:
// (0, 0, 350) - (100, 0, 300) - (0, 0, 100) = (-100, 0, -50), and rhat_1 = eta - p + r0.
TEST(ClosedLoopSystem, PaperInitialOutputsByHand) {
  const Designed s(paper_scenario());
  const ClosedLoopSystem sys = s.system(Coordinates::physical);
  const Outputs out = sys.outputs(sys.initial_state(), 0.0);
  EXPECT_EQ(Eigen::Vector3d(out.e.head<3>()), Eigen::Vector3d(-100, 0, -50));
  EXPECT_EQ(Eigen::Vector3d(out.rhat.head<3>()), Eigen::Vector3d(100, 0, -50));
  EXPECT_EQ(out.r0, Eigen::Vector3d(100, 0, 300));
  EXPECT_EQ(out.max_error(), 146.0);  // drone 2: (97, 0, 154) - (100, 0, 300) - (-100, 0, 0)
}

// Upper blocks of the error system vanish (eta_tilde -> theta_tilde -> delta_bar), so its
// spectrum is the union of -mu_eta sigma(L) (x3), sigma(I kron Ups - mu_theta L1 kron F Pi)
// and sigma(Abar_ci(w_i)). Tolerance 1e-7: the eigenvalues of L include a simple 0 and
// Ups-related blocks can be defective, whose computed eigenvalues move like eps^(1/k).
TEST(ClosedLoopSystem, ErrorSystemIsBlockLowerTriangularWithUnionSpectrum) {
  for (const Scenario& sc : test_scenarios()) {
    const Designed s(sc);
    const ClosedLoopSystem sys = s.system(Coordinates::error);
    const StateLayout& lay = sys.layout();
    const MatrixXd A = MatrixXd(sys.A());
    const Index n_eta = Index(3 * sc.drones.size());
    const Index n_theta = Index(s.graph.blind.size()) * lay.v0_dim;
    // No coupling from theta or delta into eta, none from delta into theta, none between drones' delta.
    EXPECT_EQ(A.topRightCorner(n_eta, A.cols() - n_eta).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(A.block(n_eta, n_eta + n_theta, n_theta, A.cols() - n_eta - n_theta).cwiseAbs().maxCoeff(), 0.0);
    for (std::size_t i = 0; i < sc.drones.size(); ++i)
      for (std::size_t j = 0; j < sc.drones.size(); ++j) {
        if (i == j) continue;
        const auto& oi = lay.drones[i];
        const auto& oj = lay.drones[j];
        EXPECT_EQ(A.block(oi.x, oj.x, 6 + oi.z_dim, 6 + oj.z_dim).cwiseAbs().maxCoeff(), 0.0);
      }
    // Union of the diagonal blocks' spectra.
    std::vector<std::complex<double>> blocks;
    auto append = [&](const MatrixXd& M) {
      for (auto l : sorted_eigenvalues(M)) blocks.push_back(l);
    };
    append(A.topLeftCorner(n_eta, n_eta));
    append(A.block(n_eta, n_eta, n_theta, n_theta));
    for (std::size_t i = 0; i < sc.drones.size(); ++i) {
      const auto& o = lay.drones[i];
      const MatrixXd Abar = Abar_c(s.design.drones[i], sc.drones[i].k_nominal, sc.drones[i].w);
      EXPECT_EQ((A.block(o.x, o.x, 6 + o.z_dim, 6 + o.z_dim) - Abar).cwiseAbs().maxCoeff(), 0.0);
      append(Abar);
    }
    std::vector<std::complex<double>> whole = sorted_eigenvalues(A);
    ASSERT_EQ(whole.size(), blocks.size());
    // Match greedily: every eigenvalue of A has an unused block eigenvalue nearby.
    std::vector<bool> used(blocks.size(), false);
    for (auto l : whole) {
      double best = 1e300;
      std::size_t arg = 0;
      for (std::size_t k = 0; k < blocks.size(); ++k)
        if (!used[k] && std::abs(blocks[k] - l) < best) { best = std::abs(blocks[k] - l); arg = k; }
      used[arg] = true;
      EXPECT_LT(best, 1e-7 * std::max(1.0, std::abs(l))) << sc.name << ": eigenvalue " << l;
    }
  }
}

// d/dt to_error(x) = A_err to_error(x) for EVERY physical x, not only along trajectories:
// the regulator equations and L 1 = 0 make the change of coordinates an exact conjugacy.
// to_error is affine, so its linear part applied to A x is to_error(A x) - to_error(0).
// Tolerance 1e-9 relative: X_i, Z_i come from a Sylvester solve (residual ~1e-12 |X|).
TEST(ClosedLoopSystem, ErrorMapConjugatesPhysicalToErrorDynamics) {
  for (const Scenario& sc : test_scenarios()) {
    const Designed s(sc);
    const ClosedLoopSystem phys = s.system(Coordinates::physical);
    const ClosedLoopSystem err = s.system(Coordinates::error);
    const ErrorCoordinateMap& map = err.error_map();
    const VectorXd zero = VectorXd::Zero(phys.dim());
    for (unsigned seed : {4u, 5u}) {
      const VectorXd x = 100.0 * random_vector(phys.dim(), seed);
      const VectorXd lhs = map.to_error(phys.A() * x) - map.to_error(zero);
      const VectorXd rhs = err.A() * map.to_error(x);
      EXPECT_LE((lhs - rhs).lpNorm<Eigen::Infinity>(), 1e-9 * std::max(1.0, rhs.lpNorm<Eigen::Infinity>())) << sc.name;
    }
  }
}

// to_physical(to_error(x0), 0) = x0 (the exosystem part is regenerated from the scenario,
// which at t = 0 is x0's own). 1e-12 relative: two affine maps, rounding only.
TEST(ClosedLoopSystem, CoordinateMapsRoundTripAtTimeZero) {
  for (const Scenario& sc : test_scenarios()) {
    const Designed s(sc);
    const ClosedLoopSystem err = s.system(Coordinates::error);
    const VectorXd x0 = err.initial_physical_state();
    const VectorXd back = err.to_physical(err.initial_state(), 0.0);
    EXPECT_LE((back - x0).lpNorm<Eigen::Infinity>(), 1e-12 * x0.lpNorm<Eigen::Infinity>()) << sc.name;
    // eta_c* of the initial state is the certified prediction.
    EXPECT_LE((err.consensus_bias() - certify_network(sc).consensus_bias).lpNorm<Eigen::Infinity>(), 1e-12);
  }
}

/// A chain 1 -> 2 -> ... -> N of paper-like drones, drone 1 the only seer.
Scenario chain_scenario(int n) {
  std::ostringstream j;
  j << R"({"name": "chain", "target": {"order": 1, "state0": [100, 0, 300, 0, 10, 0]}, "drones": [)";
  for (int i = 1; i <= n; ++i)
    j << (i > 1 ? "," : "") << R"({"id": )" << i << R"(, "k_nominal": 2, "w": 0.5, "sees_target": )"
      << (i == 1 ? "true" : "false") << R"(, "p0": [)" << i << R"(, 0, 100], "v0": [0, 0, 0],
         "formation": {"Phi": [[0, 0, -0.5], [0, 0, 0], [0.5, 0, 0]], "phi": [[1,0,0],[0,1,0],[0,0,1]], "h0": [0, 0, 10]}})";
  j << R"(], "edges": [)";
  for (int i = 2; i <= n; ++i) j << (i > 2 ? "," : "") << R"({"from": )" << i - 1 << R"(, "to": )" << i << "}";
  j << R"(], "gains": {"mu_eta": 3, "mu_theta": 20}, "design": {
       "controller_poles": [-0.5, -0.6, -0.7, -0.8, -0.9, -1.0, -1.1, -1.2, -1.3, -1.4, -1.5, -1.6, -1.7, -1.8, -1.9, -2.0, -2.1, -2.2],
       "observer_poles": [-1, -2, -2.5, -3, -3.5, -4]}})";
  return parse_scenario(j.str(), "chain");
}

// Storage is linear in drones + edges: doubling a chain doubles the nonzeros (up to the
// constant target block), in both coordinate systems.
TEST(ClosedLoopSystem, NonzerosGrowLinearlyWithDrones) {
  const Designed small(chain_scenario(40)), large(chain_scenario(80));
  for (Coordinates c : {Coordinates::physical, Coordinates::error}) {
    const double a = double(small.system(c).A().nonZeros()), b = double(large.system(c).A().nonZeros());
    EXPECT_NEAR(b / a, 2.0, 0.02) << to_string(c);
  }
}

}  // namespace
}  // namespace formpursuit
