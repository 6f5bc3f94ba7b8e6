#pragma once
/// @file
/// Layout: where every drone's blocks sit in the state vector of the networked loop (physical
/// and error coordinates, model.md sections 5-6), the output maps read from it, and the
/// quantities defined on a layout (consensus bias, preconditioner groups).

#include <Eigen/Dense>
#include <array>
#include <string_view>
#include <vector>

#include "formpursuit/core/enum_names.hpp"
#include "formpursuit/design/design.hpp"
#include "formpursuit/model/scenario.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/numerics/sparse.hpp"

namespace formpursuit {

enum class Coordinates { physical, error };

/// The control law in the loop: the robust IMC protocol (model.md section 5) or the
/// feedforward baseline (section 8, feedforward.hpp; physical coordinates only).
enum class Controller { robust, feedforward };

inline constexpr std::array<EnumName<Coordinates>, 2> kCoordinatesNames{
    {{Coordinates::physical, "physical"}, {Coordinates::error, "error"}}};
constexpr const auto& enum_table(Coordinates) { return kCoordinatesNames; }

inline constexpr std::array<EnumName<Controller>, 2> kControllerNames{
    {{Controller::robust, "robust"}, {Controller::feedforward, "feedforward"}}};
constexpr const auto& enum_table(Controller) { return kControllerNames; }

/// "robust" or "feedforward".
std::string_view to_string(Controller controller);

/// "physical" or "error".
std::string_view to_string(Coordinates coords);

/// Offsets of one drone's blocks in a state vector (-1 where the block does not exist).
struct DroneOffsets {
  Eigen::Index x{-1};      ///< x_i = col(p_i, v_i) (physical) or x_bar_i (error); 6 entries
  Eigen::Index eta{-1};    ///< eta_i (physical) or eta_tilde_i (error); 3 entries
  Eigen::Index theta{-1};  ///< theta_i or theta_tilde_i, 3(n+1) entries; -1 for a seer
  Eigen::Index z{-1};      ///< z_i or z_bar_i; z_dim entries
  Eigen::Index h{-1};      ///< h_i, h_dim entries; physical coordinates only
  /// a_i (physical) or a_bar_i (error), the applied acceleration of an inner-loop lag
  /// (model.md section 12, design/lag.hpp); 3 entries; -1 for a drone without lag.
  Eigen::Index a{-1};
  Eigen::Index z_dim{0};   ///< 6 + 3 m_i
  Eigen::Index h_dim{0};   ///< n_i (0 without formation)
};

/// Where everything sits in the state of one coordinate system.
struct StateLayout {
  Coordinates coords{Coordinates::physical};
  std::vector<DroneOffsets> drones;  ///< indexed like Scenario::drones
  Eigen::Index v0{-1};               ///< target state (physical only), v0_dim entries
  Eigen::Index v0_dim{0};            ///< 3(n+1)
  Eigen::Index dim{0};

  /// The layout of the physical state col(x, eta, theta_B, z, a_L, v0, h) described above
  /// (a_L: the a_i of the drones with a lag, ascending index).
  static StateLayout physical(const Scenario& scenario, const GraphAnalysis& graph,
                              const NetworkDesign& design);
  /// The layout of the error state col(eta_tilde, theta_tilde_B, delta_bar_1..N),
  /// delta_bar_i = col(x_bar_i, z_bar_i, a_bar_i) (a_bar_i with a lag only).
  static StateLayout error(const Scenario& scenario, const GraphAnalysis& graph,
                           const NetworkDesign& design);
};

/// The blocks of the GMRES preconditioner (CvodeOptions::groups): every state gets its
/// drone's rank in a topological order of the graph's strongly connected components (sources
/// first; by index inside a component), -1 for the shared exosystem states v0. On an acyclic
/// graph every coupling then runs from a lower rank to a higher one and nothing is dropped.
std::vector<int> state_groups(const StateLayout& layout, const GraphAnalysis& graph);

/// Linear maps from the *physical* state to per-drone quantities, each 3N x dim (drone by
/// drone, x y z; r0 is 3 x dim):
///   p_i, v_i, u_i = K_i z_i, e_i = p_i - Pi v0 - phi_i h_i, eta_i,
///   rhat_i = eta_i - p_i + Pi v0 (seer) or Pi theta_i (blind), r0 = Pi v0.
struct OutputMatrices {
  SparseMatrixCSR p, v, u, e, eta, rhat, r0;
};

/// The physical quantities at one time, 3N entries each (drone by drone), r0 3 entries.
struct Outputs {
  Eigen::VectorXd p, v, u, e, eta, rhat;
  Eigen::Vector3d r0{Eigen::Vector3d::Zero()};
  /// max over drones of ||e_i||_inf (the contract's max|e|).
  double max_error() const;
  /// max over drones of ||u_i||_inf.
  double max_input() const;
};

/// Places the exosystem states last in a physical layout: v0 at `offset`, then every drone's
/// h_i; sets s.v0, the h offsets and dims, and s.dim. Shared by both laws' layouts.
void append_exosystem_states(StateLayout& s, const Scenario& scenario, Eigen::Index offset);

/// eta_c* = sum_i nu_i (eta_i - p_i) of a physical state (invariant along the flow): the
/// network layer's consensus_bias with eta_bar read from the state.
Eigen::Vector3d consensus_bias(const GraphAnalysis& graph, const StateLayout& layout,
                               const Eigen::Ref<const Eigen::VectorXd>& x);

}  // namespace formpursuit
