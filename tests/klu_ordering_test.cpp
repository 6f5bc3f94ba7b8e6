// CvodeOptions::klu_ordering: AMD (0) instead of SUNDIALS' COLAMD (1) changes only KLU's pivots,
// so the trajectory agrees to the integrator's tolerance; anything else is refused.
#include <gtest/gtest.h>

#include <stdexcept>

#include "formpursuit/design/design.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/ode/integrate.hpp"

namespace formpursuit {
namespace {

Eigen::VectorXd klu_ordering_final_state(const ClosedLoopSystem& system, int ordering) {
  CvodeOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-10;
  o.klu_ordering = ordering;
  Eigen::VectorXd last;
  make_cvode_integrator(system.A(), o)->integrate(system.initial_state(), {0.0, 1.0, 2.0},
                                                  [&](std::size_t, double, const Eigen::Ref<const Eigen::VectorXd>& x) {
                                                    last = x;
                                                    return true;
                                                  });
  return last;
}

TEST(KluOrdering, AmdAgreesWithColamdToTheTolerance) {
  GenerateOptions g;
  g.drones = 30;
  g.seers = 3;
  g.graph = GeneratedGraph::lattice;
  const Scenario scenario = generate_scenario(g);
  const ClosedLoopSystem system(scenario, analyze_graph(scenario), design_network(scenario), Coordinates::physical);
  const Eigen::VectorXd colamd = klu_ordering_final_state(system, 1);
  const Eigen::VectorXd amd = klu_ordering_final_state(system, 0);
  ASSERT_EQ(colamd.size(), amd.size());
  // Both runs meet rtol = atol = 1e-10 per step; the two error sequences differ only by the
  // solve's rounding, so they agree far below the states' size (|x| ~ 1e2 .. 1e3): 1e-6
  // relative leaves room for the accumulated local errors of ~1e3 steps.
  EXPECT_LE((colamd - amd).cwiseAbs().maxCoeff(), 1e-6 * colamd.cwiseAbs().maxCoeff());
}

TEST(KluOrdering, OnlyAmdOrColamd) {
  GenerateOptions g;
  g.drones = 4;
  g.seers = 1;
  const Scenario scenario = generate_scenario(g);
  const ClosedLoopSystem system(scenario, analyze_graph(scenario), design_network(scenario), Coordinates::physical);
  EXPECT_THROW(klu_ordering_final_state(system, 2), std::invalid_argument);
}

}  // namespace
}  // namespace formpursuit
