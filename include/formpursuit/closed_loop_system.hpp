#pragma once
/// @file
/// Closed-loop system: the whole networked protocol of model.md section 5 as one constant
/// linear ODE x' = A x, assembled sparsely, in two coordinate systems.
///
/// **Physical coordinates** (model.md sections 1, 2, 4, 5; eq. 10, 16, 18, 22, 29), with
/// N drones, B the blind ones, target order n and controller orders 6 + 3 m_i:
///
///     x = col(x_1..x_N, eta_1..eta_N, theta_b (b in B, ascending), z_1..z_N, v0, h_1..h_N)
///
/// of dimension 6N + 3N + 3(n+1)|B| + sum_i (6 + 3 m_i) + 3(n+1) + sum_i n_i (144 for the
/// paper scenario). Every block is exactly the protocol: the true drone A_i(k_i* + w_i),
/// u_i = K_i z_i, z_i' = Gc_i z_i + Gin_i ehat_i, the eta and theta estimators, and the
/// exosystem (v0, h_i) that generates the target and the formation.
///
/// **Error coordinates** (model.md section 6):
///
///     xi = col(eta_tilde (3N), theta_tilde_b (b in B), delta_bar_1..delta_bar_N),
///     delta_bar_i = col(x_bar_i (6), z_bar_i (6 + 3 m_i))
///
/// of dimension 3N + 3(n+1)|B| + sum_i (12 + 3 m_i) (126 for the paper), block lower
/// triangular (eta_tilde -> theta_tilde -> delta_bar_i), its diagonal blocks being
/// -mu_eta L kron I3, I kron Ups - mu_theta L1 kron F Pi and Abar_ci(w_i).
///
/// Assembly and storage are linear in drones + edges: the graph enters only through the
/// nonzeros of GraphAnalysis::L, never through a dense N x N object.

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <optional>
#include <string_view>
#include <vector>

#include "formpursuit/design.hpp"
#include "formpursuit/graph.hpp"
#include "formpursuit/scenario.hpp"

namespace formpursuit {

/// Row-major (CSR) sparse matrix: the storage SUNDIALS' CSR matrices and KLU want.
using SparseMatrixRM = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;

enum class Coordinates { physical, error };

/// The control law in the loop: the robust IMC protocol (model.md section 5) or the
/// feedforward baseline (section 8, feedforward.hpp; physical coordinates only).
enum class Controller { robust, feedforward };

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

  /// The layout of the physical state col(x, eta, theta_B, z, v0, h) described above.
  static StateLayout physical(const Scenario& scenario, const GraphAnalysis& graph,
                              const NetworkDesign& design);
  /// The layout of the error state col(eta_tilde, theta_tilde_B, delta_bar_1..N).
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
  SparseMatrixRM p, v, u, e, eta, rhat, r0;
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

/// The affine change of coordinates between the physical and the error state
/// (model.md section 6): with varpi_i = col(h_i, v0) and X_i, Z_i from the regulator
/// equations at the true w_i,
///   x_bar_i = x_i - X_i varpi_i,  z_bar_i = z_i - Z_i varpi_i,
///   eta_tilde = eta - p - 1 kron eta_c*,  theta_tilde_b = theta_b - v0 - col(eta_c*, 0).
class ErrorCoordinateMap {
 public:
  /// @param consensus_bias  eta_c* of the run (see consensus_bias()).
  /// @throws NumericalError if a drone's regulator equations are not solvable
  ///         (sigma(Abar_ci(w_i)) meets sigma(Ups_i)).
  ErrorCoordinateMap(const Scenario& scenario, const GraphAnalysis& graph,
                     const NetworkDesign& design, const Eigen::Vector3d& consensus_bias);

  /// xi from a physical state (which carries its own v0 and h_i): exact at any time.
  Eigen::VectorXd to_error(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// The physical state at time t from xi(t), with the exosystem v0(t), h_i(t) propagated
  /// exactly from the scenario's v0(0), h_i(0) (target_state(), expm(Phi_i t) h_i(0)).
  Eigen::VectorXd to_physical(const Eigen::Ref<const Eigen::VectorXd>& xi, double t) const;
  /// The exosystem part of the physical state at t: v0(t) and h_i(t) written into `x`.
  void write_exosystem(double t, Eigen::Ref<Eigen::VectorXd> x) const;

  const StateLayout& physical_layout() const { return physical_; }
  const StateLayout& error_layout() const { return error_; }
  const Eigen::Vector3d& consensus_bias() const { return bias_; }
  /// X_i (6 x d_i) and Z_i ((6 + 3 m_i) x d_i) of drone `index`.
  const Eigen::MatrixXd& X(std::size_t index) const { return X_[index]; }
  const Eigen::MatrixXd& Z(std::size_t index) const { return Z_[index]; }

 private:
  Target target_;
  std::vector<Formation> formations_;
  StateLayout physical_, error_;
  std::vector<Eigen::MatrixXd> X_, Z_;
  Eigen::Vector3d bias_;
  /// Drones grouped by identical Phi_i, so expm(Phi t) is computed once per group.
  std::vector<std::vector<std::size_t>> phi_groups_;
};

/// The networked closed loop x' = A x in one coordinate system, with its initial state and
/// the maps to the physical quantities.
class ClosedLoopSystem {
 public:
  /// @param graph   analyze_graph(scenario) (L, blind, seers, nu).
  /// @param design  design_network(scenario).
  /// @param controller  the law in the loop; the feedforward baseline exists in physical
  ///                    coordinates only (its layout has theta for every drone and no z).
  /// @throws NumericalError (error coordinates only) if a regulator equation is singular.
  /// @throws UsageError for the feedforward controller in error coordinates.
  ClosedLoopSystem(const Scenario& scenario, const GraphAnalysis& graph,
                   const NetworkDesign& design, Coordinates coords,
                   Controller controller = Controller::robust);

  Coordinates coordinates() const { return layout_.coords; }
  Controller controller() const { return controller_; }
  Eigen::Index dim() const { return layout_.dim; }
  /// dim x dim, compressed, CSR, exact zeros pruned.
  const SparseMatrixRM& A() const { return A_; }
  const StateLayout& layout() const { return layout_; }
  const StateLayout& physical_layout() const { return physical_layout_; }
  /// The physical A (the same object as A() in physical coordinates).
  const SparseMatrixRM& physical_A() const;
  const OutputMatrices& physical_outputs() const { return outputs_; }

  /// x(0) in physical coordinates from the scenario (p0, v0, initial eta/theta/z, v0(0), h0).
  const Eigen::VectorXd& initial_physical_state() const { return x0_physical_; }
  /// The initial state in this system's coordinates.
  Eigen::VectorXd initial_state() const;
  /// The physical state at time t from a state of this system (identity when physical).
  Eigen::VectorXd to_physical(const Eigen::Ref<const Eigen::VectorXd>& state, double t) const;
  /// The physical quantities at time t. In error coordinates e_i = C x_bar_i is read
  /// directly (no cancellation), the rest is reconstructed through to_physical().
  Outputs outputs(const Eigen::Ref<const Eigen::VectorXd>& state, double t) const;
  /// eta_c* = (nu^T kron I3)(eta(0) - p(0)) of this run's initial state.
  const Eigen::Vector3d& consensus_bias() const { return bias_; }
  /// The coordinate map (present in error coordinates; built on demand otherwise).
  const ErrorCoordinateMap& error_map() const;

 private:
  // Copies (linear in drones + edges), so the system owns everything it refers to.
  Scenario scenario_;
  GraphAnalysis graph_;
  NetworkDesign design_;
  StateLayout layout_, physical_layout_;
  SparseMatrixRM A_;
  mutable std::optional<SparseMatrixRM> physical_A_;
  OutputMatrices outputs_;
  Eigen::VectorXd x0_physical_;
  Eigen::Vector3d bias_;
  mutable std::optional<ErrorCoordinateMap> map_;
  Controller controller_{Controller::robust};
};

/// The physical closed-loop matrix (model.md section 5), true dampings k_i* + w_i.
SparseMatrixRM assemble_physical(const Scenario& scenario, const GraphAnalysis& graph,
                                 const NetworkDesign& design, const StateLayout& layout);

/// The error-coordinate matrix (model.md section 6), using Abar_c(design_i, k_i*, w_i).
SparseMatrixRM assemble_error(const Scenario& scenario, const GraphAnalysis& graph,
                              const NetworkDesign& design, const StateLayout& layout);

/// The output maps of the physical layout.
OutputMatrices assemble_outputs(const Scenario& scenario, const GraphAnalysis& graph,
                                const NetworkDesign& design, const StateLayout& layout);

/// The scenario's initial physical state.
Eigen::VectorXd initial_physical_state(const Scenario& scenario, const NetworkDesign& design,
                                       const StateLayout& layout);

/// eta_c* = sum_i nu_i (eta_i - p_i) of a physical state (invariant along the flow).
Eigen::Vector3d consensus_bias(const GraphAnalysis& graph, const StateLayout& layout,
                               const Eigen::Ref<const Eigen::VectorXd>& x);

}  // namespace formpursuit
