#pragma once
/// @file
/// Design: the per-drone controller synthesis (internal model, K_i by pole placement on the
/// augmented plant, L_i by observer placement) and the network-level estimator gain F.

#include <Eigen/Dense>
#include <vector>

#include "formpursuit/model/exosystem.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/design/internal_model.hpp"
#include "formpursuit/design/pole_placement.hpp"
#include "formpursuit/design/riccati.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// Drone model matrices of model.md section 1 for damping k:
/// A = [[0, 1], [0, -k]] kron I3, B = [[0], [1]] kron I3, C = [1, 0] kron I3.
Eigen::MatrixXd drone_A(double k);
Eigen::MatrixXd drone_B();
Eigen::MatrixXd drone_C();

/// Everything one drone's local IMC controller needs (model.md section 5).
struct DroneDesign {
  int id{0};
  VirtualLeader leader;      ///< Ups_i, Pi_i
  InternalModel imodel;      ///< q, m, g1, g2, G1, G2
  std::array<PoleList, 3> controller_poles;  ///< as dealt to x, y, z
  std::array<PoleList, 3> observer_poles;
  Eigen::MatrixXd K;         ///< 3 x (6 + 3m) = [K1, K2]
  Eigen::MatrixXd L;         ///< 6 x 3
  Eigen::MatrixXd A_nominal; ///< A_io (6 x 6)
  Eigen::MatrixXd Gc;        ///< (6+3m) square controller matrix of eq. 29
  Eigen::MatrixXd Gin;       ///< col(L, G2), (6+3m) x 3
  int controller_dim() const { return static_cast<int>(Gc.rows()); }
};

/// Designs drone `index` of the scenario.
/// @throws ScenarioError for pole lists of the wrong length (naming the count needed)
/// @throws DesignError if a placement is infeasible.
DroneDesign design_drone(const Scenario& scenario, std::size_t index);

/// The whole network's design: the Riccati solution and one DroneDesign per drone.
struct NetworkDesign {
  RiccatiSolution riccati;
  std::vector<DroneDesign> drones;  ///< indexed like Scenario::drones
  std::size_t distinct_designs{0};  ///< design_drone calls made (one per distinct input set)
};

/// Designs every drone. design_drone runs once per distinct set of the inputs it reads (k_i*,
/// the target order, Phi_i, phi_i and the pole lists of the drone's design block, compared
/// bit for bit, no tolerance; not w_i): the other drones get a copy with their own id, which
/// is bit-identical to designing them separately.
/// @throws ScenarioError, DesignError as design_drone, for the first drone (by index) that
///         fails; ScenarioError if an initial.z entry has the wrong length.
NetworkDesign design_network(const Scenario& scenario);

}  // namespace formpursuit
