// design_network designs once per distinct input set (k_i*, target order, Phi_i, phi_i, pole
// lists) and copies: the copies must be bit-identical to designing each drone separately.

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "formpursuit/design/design.hpp"
#include "formpursuit/model/generate.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

// Exact (==) comparison of everything a DroneDesign holds but the id (a shared design carries
// the first sharing drone's id).
void expect_bit_identical(const DroneDesign& a, const DroneDesign& b, int id) {
  EXPECT_EQ(a.K, b.K) << "drone " << id;
  EXPECT_EQ(a.L, b.L) << "drone " << id;
  EXPECT_EQ(a.Gc, b.Gc) << "drone " << id;
  EXPECT_EQ(a.Gin, b.Gin) << "drone " << id;
  EXPECT_EQ(a.A_nominal, b.A_nominal) << "drone " << id;
  EXPECT_EQ(a.leader.Ups_i, b.leader.Ups_i) << "drone " << id;
  EXPECT_EQ(a.leader.Pi_i, b.leader.Pi_i) << "drone " << id;
  EXPECT_EQ(a.imodel.min_poly, b.imodel.min_poly) << "drone " << id;
  EXPECT_EQ(a.imodel.G1, b.imodel.G1) << "drone " << id;
  EXPECT_EQ(a.imodel.G2, b.imodel.G2) << "drone " << id;
  EXPECT_EQ(a.controller_poles, b.controller_poles) << "drone " << id;
  EXPECT_EQ(a.observer_poles, b.observer_poles) << "drone " << id;
}

Scenario generated(int n) { return test::generated_scenario(n, 3, 11); }

TEST(DesignCache, SharedParametersGiveTheSeparateDesignsBitForBit) {
  Scenario s = generated(40);
  // Three damping values shared by all drones; the w_i stay distinct (design does not read them).
  const double k[] = {0.75, 1.5, 3.25};
  for (std::size_t i = 0; i < s.drones.size(); ++i) s.drones[i].k_nominal = k[i % 3];
  const NetworkDesign net = design_network(s);
  ASSERT_EQ(net.drones.size(), s.drones.size());
  EXPECT_EQ(net.distinct_designs, 3u);
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    // Drones 0, 1, 2 design; every later drone shares the design (the same object) of drone i % 3.
    EXPECT_EQ(net.drones[i].id, s.drones[i % 3].id);
    EXPECT_EQ(&net.drones[i], &net.drones[i % 3]);
    EXPECT_EQ(net.drones.shared(i).get(), &net.drones[i]);
    expect_bit_identical(net.drones[i], design_drone(s, i), s.drones[i].id);
  }
  // Iteration visits every drone's design in drone order.
  std::size_t visited = 0;
  for (const DroneDesign& d : net.drones) EXPECT_EQ(&d, &net.drones[visited++]);
  EXPECT_EQ(visited, s.drones.size());
  EXPECT_EQ(net.drones.end() - net.drones.begin(), static_cast<std::ptrdiff_t>(s.drones.size()));
  // A copy of the network design copies the handles, not the designs.
  const NetworkDesign copy = net;
  EXPECT_EQ(&copy.drones[7], &net.drones[7]);
  // Different k_i* still give different gains.
  EXPECT_NE(net.drones[0].K, net.drones[1].K);
  EXPECT_NE(net.drones[0].L, net.drones[1].L);
  EXPECT_EQ(net.drones[0].K, net.drones[3].K);
}

TEST(DesignCache, DistinctParametersAreDesignedSeparately) {
  const Scenario s = generated(30);  // k_i* uniform in [0.5, 4] with 3 decimals
  const NetworkDesign net = design_network(s);
  std::set<double> ks;
  for (const auto& d : s.drones) ks.insert(d.k_nominal);
  EXPECT_EQ(net.distinct_designs, ks.size());
  for (std::size_t i = 0; i < s.drones.size(); ++i) expect_bit_identical(net.drones[i], design_drone(s, i), s.drones[i].id);
  for (std::size_t i = 1; i < s.drones.size(); ++i) {
    if (s.drones[i].k_nominal != s.drones[0].k_nominal) {
      EXPECT_NE(net.drones[i].K, net.drones[0].K);
    }
  }
}

TEST(DesignCache, OwnDesignBlockFormationAndOrderArePartOfTheKey) {
  Scenario s = generated(12);
  for (auto& d : s.drones) d.k_nominal = 2.0;
  // Drone 2: its own block with the global poles (same key); drone 3: a shifted pole.
  s.drones[2].design = s.design;
  DesignSpec shifted = s.design;
  shifted.controller_poles.flat[0] -= 0.05;
  s.drones[3].design = shifted;
  // Drone 4: another formation frequency (same minimal-polynomial degree, other Phi).
  s.drones[4].formation.Phi *= 2.0;
  // Drone 5: a bitwise different k (-0.0 vs 0.0 style: one ulp).
  s.drones[5].k_nominal = std::nextafter(2.0, 3.0);
  const NetworkDesign net = design_network(s);
  EXPECT_EQ(net.distinct_designs, 4u);
  for (std::size_t i = 0; i < s.drones.size(); ++i) expect_bit_identical(net.drones[i], design_drone(s, i), s.drones[i].id);
  EXPECT_EQ(net.drones[2].K, net.drones[0].K);
  EXPECT_NE(net.drones[3].K, net.drones[0].K);
  EXPECT_NE(net.drones[4].Gc, net.drones[0].Gc);
  // One ulp of k* need not change K (K's damping entry k1 + k* rounds to the same double):
  // the design is still its own, as A_nominal = drone_A(k*) shows.
  EXPECT_NE(net.drones[5].A_nominal, net.drones[0].A_nominal);
}

TEST(DesignCache, PaperScenarioUnchanged) {
  const Scenario s = paper_scenario();
  const NetworkDesign net = design_network(s);
  for (std::size_t i = 0; i < s.drones.size(); ++i) expect_bit_identical(net.drones[i], design_drone(s, i), s.drones[i].id);
}

}  // namespace
}  // namespace formpursuit
