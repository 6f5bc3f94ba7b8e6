// Properties of the feedforward baseline (model.md section 8): its gains, its assembled
// matrix against a literal evaluation of the law, that it tracks exactly when w = 0, and
// that with w != 0 it leaves the persistent error the true regulator equations predict.

#include <gtest/gtest.h>

#include <algorithm>
#include <complex>
#include <random>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/exosystem.hpp"
#include "formpursuit/loop/feedforward.hpp"
#include "formpursuit/loop/loop_factory.hpp"
#include "formpursuit/ode/integrate.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

Scenario paper_with_w(double w) {
  Scenario s = paper_scenario();
  for (Drone& d : s.drones) d.w = w;
  return s;
}

TEST(Feedforward, StateGainPlacesEachAxisAtItsFirstTwoControllerPoles) {
  const Scenario s = paper_scenario();
  const NetworkDesign design = design_network(s);
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    const FeedforwardGains g = design_feedforward(design.drones[i], s.drones[i].k_nominal);
    const MatrixXd Acl = drone_A(s.drones[i].k_nominal) + drone_B() * g.Kx;
    for (Index a = 0; a < 3; ++a) {
      MatrixXd block(2, 2);
      block << Acl(a, a), Acl(a, 3 + a), Acl(3 + a, a), Acl(3 + a, 3 + a);
      const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(block, false).eigenvalues();
      std::vector<double> eig{ev(0).real(), ev(1).real()};
      std::sort(eig.begin(), eig.end());
      std::vector<double> want{design.drones[i].controller_poles[a][0].real(), design.drones[i].controller_poles[a][1].real()};
      std::sort(want.begin(), want.end());
      // 2 x 2 placement of well-separated real poles: exact up to rounding.
      EXPECT_NEAR(eig[0], want[0], 1e-12);
      EXPECT_NEAR(eig[1], want[1], 1e-12);
    }
  }
  // The paper's x axis gets -0.5 and -0.8 (model.md section 8).
  EXPECT_DOUBLE_EQ(design.drones[0].controller_poles[0][0].real(), -0.5);
  EXPECT_DOUBLE_EQ(design.drones[0].controller_poles[0][1].real(), -0.8);
}

TEST(Feedforward, ClosedFormSolvesTheNominalRegulatorEquations) {
  const Scenario s = paper_scenario();
  const NetworkDesign design = design_network(s);
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    const DroneDesign& dd = design.drones[i];
    const FeedforwardGains g = design_feedforward(dd, s.drones[i].k_nominal);
    const MatrixXd lhs = g.Xo * dd.leader.Ups_i;
    const MatrixXd rhs = drone_A(s.drones[i].k_nominal) * g.Xo + drone_B() * g.Uo;
    // Entries are sums of a few products of numbers <= 4: rounding only.
    EXPECT_LT((lhs - rhs).norm(), 1e-12);
    EXPECT_LT((drone_C() * g.Xo - dd.leader.Pi_i).norm(), 1e-15);
  }
}

TEST(Feedforward, MatrixIsTheLiteralLaw) {
  const Scenario s = paper_scenario();
  const GraphAnalysis graph = analyze_graph(s);
  const NetworkDesign design = design_network(s);
  const ClosedLoopSystem sys = assemble_loop(s, graph, design, Coordinates::physical, Controller::feedforward);
  const StateLayout& L = sys.layout();
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  VectorXd x(L.dim);
  for (Index k = 0; k < x.size(); ++k) x(k) = u(gen);
  const VectorXd f = sys.A() * x;
  const MatrixXd Ups = target_Ups(1), Pi = target_Pi(1), &F = design.riccati.F;
  const MatrixXd Ld = MatrixXd(graph.L);
  const VectorXd v0 = x.segment(L.v0, L.v0_dim);
  VectorXd want(L.dim);
  auto p = [&](std::size_t j) { return VectorXd(x.segment(L.drones[j].x, 3)); };
  auto eta = [&](std::size_t j) { return VectorXd(x.segment(L.drones[j].eta, 3)); };
  auto theta = [&](std::size_t j) { return VectorXd(x.segment(L.drones[j].theta, 6)); };
  auto rhat = [&](std::size_t j) { return s.drones[j].sees_target ? VectorXd(eta(j) - p(j) + Pi * v0) : VectorXd(Pi * theta(j)); };
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    const auto& o = L.drones[i];
    const Drone& d = s.drones[i];
    const FeedforwardGains g = design_feedforward(design.drones[i], d.k_nominal);
    VectorXd varpihat(3 + 6), xhat(6);
    varpihat << x.segment(o.h, 3), theta(i);
    xhat << eta(i), x.segment(o.x + 3, 3);
    const VectorXd ui = g.Kx * (xhat - g.Xo * varpihat) + g.Uo * varpihat;
    want.segment(o.x, 6) = drone_A(d.k_nominal + d.w) * x.segment(o.x, 6) + drone_B() * ui;
    VectorXd deta = x.segment(o.x + 3, 3), dtheta = Ups * theta(i);
    for (std::size_t j = 0; j < s.drones.size(); ++j) {
      const double a = i == j ? 0.0 : -Ld(static_cast<Index>(i), static_cast<Index>(j));
      deta += s.gains.mu_eta * a * (eta(j) - eta(i) - (p(j) - p(i)));
      if (!d.sees_target) dtheta += s.gains.mu_theta * F * a * (rhat(j) - rhat(i));
    }
    if (d.sees_target) dtheta += s.gains.mu_theta * F * (rhat(i) - Pi * theta(i));
    want.segment(o.eta, 3) = deta;
    want.segment(o.theta, 6) = dtheta;
    want.segment(o.h, 3) = d.formation.Phi * x.segment(o.h, 3);
  }
  want.segment(L.v0, 6) = Ups * v0;
  // Random O(1) states, coefficients up to mu_theta |F| ~ 40: rounding only.
  EXPECT_LT((f - want).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_EQ(L.dim, 24 + 12 + 24 + 6 + 12);
}

TEST(Feedforward, ErrorCoordinatesAreRejected) {
  const Scenario s = paper_scenario();
  EXPECT_THROW(assemble_loop(s, analyze_graph(s), design_network(s), Coordinates::error, Controller::feedforward),
               UsageError);
}

TEST(Feedforward, TracksExactlyWithoutUncertainty) {
  SimulationOptions o;
  o.controller = Controller::feedforward;
  o.method = SimulationMethod::expm;
  const SimulationSummary s = simulate(paper_with_w(0.0), o);
  EXPECT_LT(s.network_abscissa, 0.0);
  // Slowest mode -0.33 (consensus): 146 m e^{-0.33 * 60} ~ 4e-7 m, far below the 1e-4 m bound.
  EXPECT_LT(s.final_error, 1e-4);
  EXPECT_GT(s.initial_error, 100.0);
}

/// max over the output times in [t_from, t_end] of drone i's ||e_i||_inf, simulated and predicted.
struct LateErrors {
  std::vector<double> simulated, predicted;
};

LateErrors late_errors(const Scenario& s, double t_from) {
  const GraphAnalysis graph = analyze_graph(s);
  const NetworkDesign design = design_network(s);
  const ClosedLoopSystem sys = assemble_loop(s, graph, design, Coordinates::physical, Controller::feedforward);
  const auto steady = feedforward_steady_errors(s, design);
  const std::size_t N = s.drones.size();
  LateErrors r{std::vector<double>(N, 0.0), std::vector<double>(N, 0.0)};
  auto exact = make_exact_integrator(sys.A());
  exact->integrate(sys.initial_state(), output_times(60.0, 0.05),
                   [&](std::size_t, double t, const Eigen::Ref<const VectorXd>& x) {
                     if (t < t_from) return true;
                     const VectorXd e = sys.physical_outputs().e * x;
                     for (std::size_t i = 0; i < N; ++i) {
                       r.simulated[i] = std::max(r.simulated[i], e.segment<3>(static_cast<Index>(3 * i)).lpNorm<Eigen::Infinity>());
                       const VectorXd pred = steady[i].E * virtual_leader_state(s, i, t);
                       r.predicted[i] = std::max(r.predicted[i], pred.lpNorm<Eigen::Infinity>());
                     }
                     return true;
                   });
  return r;
}

TEST(Feedforward, UncertaintyLeavesThePersistentErrorTheRegulatorEquationsPredict) {
  const Scenario s = paper_with_w(0.5);
  const LateErrors r = late_errors(s, 40.0);
  const auto steady = feedforward_steady_errors(s, design_network(s));
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    EXPECT_GT(r.simulated[i], 0.1) << "drone " << s.drones[i].id;   // persistent
    EXPECT_LT(r.simulated[i], 100.0) << "drone " << s.drones[i].id; // bounded
    // The slowest transient is drone 1's mode of A_1(1.5) + B K_x, (-1.8 + sqrt(1.64)) / 2 = -0.26/s:
    // from e(0) ~ 150 m it is ~5e-3 m at t = 40 s; 0.02 m is 0.1 % of the ~27 m steady amplitude.
    EXPECT_NEAR(r.simulated[i], r.predicted[i], 0.02) << "drone " << s.drones[i].id;
    EXPECT_LT(steady[i].residual, 1e-10);
    // The amplitude over the whole grid is the steady error's, which is periodic + constant.
    EXPECT_NEAR(steady[i].amplitude, r.predicted[i], 1e-3 * steady[i].amplitude + 1e-9);
  }
}

TEST(Feedforward, SimulateCommandRunsTheBaseline) {
  const auto r = test::run_cli("simulate --controller feedforward --t-end 10");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("controller: feedforward"), std::string::npos) << r.out;
  const auto a = test::run_cli("analyze");
  EXPECT_EQ(a.exit_code, 0) << a.err;
  EXPECT_NE(a.out.find("Feedforward baseline"), std::string::npos) << a.out;
}

}  // namespace
}  // namespace formpursuit
