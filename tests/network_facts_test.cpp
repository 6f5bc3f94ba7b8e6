// The single homes of the network facts every stage shares: the consensus abscissa, eta_c*
// (from the scenario and from a physical state) and the nominal Hurwitz check.
//
// Exact comparisons: eta_c* is the same sum computed in the same order from the same numbers,
// whether read from the scenario or from the loop's initial state.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/network/graph.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(ConsensusAbscissa, ScalesTheSlowestNonzeroMode) {
  GraphAnalysis g;
  g.L_min_nonzero_real = 0.5;
  EXPECT_EQ(consensus_abscissa(g, 2.0), -1.0);
}

TEST(ConsensusAbscissa, OneDroneHasNoConsensusModes) {
  GraphAnalysis g;
  g.L_min_nonzero_real = kInf;  // L = 0: no nonzero eigenvalue
  EXPECT_EQ(consensus_abscissa(g, 0.0), -kInf);  // not 0 * inf = nan
  EXPECT_EQ(consensus_abscissa(g, 1.0), -kInf);
}

TEST(ConsensusBias, ScenarioAndLoopStateAgreeExactly) {
  for (const Scenario& sc : {paper_scenario(), test::load_data_scenario("swarm-6.json")}) {
    const NetworkCertificate cert = certify_network(sc, 1);
    const ClosedLoopSystem loop(sc, cert.graph, cert.design, Coordinates::physical);
    EXPECT_EQ(cert.consensus_bias, consensus_bias(cert.graph, sc));
    EXPECT_EQ(cert.consensus_bias, loop.consensus_bias());
  }
}

TEST(ConsensusBias, WeightsByNu) {
  GraphAnalysis g;
  g.nu = Eigen::Vector3d(0.25, 0.0, 0.75);
  const Eigen::Vector3d bias = consensus_bias(g, [](std::size_t i) { return Eigen::Vector3d::Constant(double(i + 1)); });
  EXPECT_EQ(bias, Eigen::Vector3d::Constant(0.25 * 1.0 + 0.75 * 3.0));
}

TEST(NominalHurwitz, NegativePassesZeroAndNanFail) {
  Drone d;
  d.id = 7;
  EXPECT_NO_THROW(require_nominal_hurwitz(d, -1e-3));
  EXPECT_THROW(require_nominal_hurwitz(d, 0.0), DesignError);
  EXPECT_THROW(require_nominal_hurwitz(d, std::numeric_limits<double>::quiet_NaN()), DesignError);
}

TEST(NetworkAbscissa, CertificateIsTheMaxOfItsBlocks) {
  const Scenario sc = paper_scenario();
  const NetworkCertificate cert = certify_network(sc, 1);
  double expected = std::max(cert.theta_error_abscissa, cert.consensus_abscissa);
  for (const auto& d : cert.drones) expected = std::max(expected, d.abscissa);
  EXPECT_EQ(cert.network_abscissa, expected);
  EXPECT_EQ(cert.consensus_abscissa, consensus_abscissa(cert.graph, sc.gains.mu_eta));
}

}  // namespace
}  // namespace formpursuit
