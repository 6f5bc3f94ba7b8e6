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
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "formpursuit/design/design.hpp"
#include "formpursuit/loop/layout.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// The affine change of coordinates between the physical and the error state
/// (model.md section 6): with varpi_i = col(h_i, v0) and X_i, Z_i from the regulator
/// equations at the true w_i,
///   x_bar_i = x_i - X_i varpi_i,  z_bar_i = z_i - Z_i varpi_i,  a_bar_i = a_i - Xa_i varpi_i (lag),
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
  std::vector<Eigen::MatrixXd> X_, Z_, Xa_;  ///< Xa_: 3 x d_i with a lag (a_bar_i = a_i - Xa_i varpi_i), else 0 x d_i
  Eigen::Vector3d bias_;
  /// Drones grouped by identical Phi_i, so expm(Phi t) is computed once per group.
  std::vector<std::vector<std::size_t>> phi_groups_;
};

/// What a law's factory assembles for ClosedLoopSystem: the loop in one coordinate system and
/// its physical output maps and initial state.
struct LoopAssembly {
  Controller controller{Controller::robust};
  StateLayout layout;            ///< of A
  StateLayout physical_layout;   ///< of the outputs and x0 (= layout in physical coordinates)
  SparseMatrixCSR A;
  OutputMatrices outputs;        ///< on the physical layout
  Eigen::VectorXd x0_physical;
};

/// The robust IMC law's assembly in `coords` (model.md sections 5 and 6).
LoopAssembly robust_loop_assembly(const Scenario& scenario, const GraphAnalysis& graph, const NetworkDesign& design,
                                  Coordinates coords);

/// The networked closed loop x' = A x in one coordinate system, with its initial state and
/// the maps to the physical quantities.
///
/// Ownership: the loop keeps the stages it was assembled from (scenario, graph, design: read
/// again by the lazy physical_A() and error_map()) through shared pointers to const. The
/// constructors taking shared pointers share the caller's objects (no copy: a generated
/// drone's design and graph data are several kB, docs/performance.md section 15); those
/// taking references make one shared copy of each. Either way the loop stays valid after the
/// caller's objects are gone.
class ClosedLoopSystem {
 public:
  /// The robust IMC loop (model.md section 5) in `coords`, assembled by robust_loop_assembly.
  /// @param graph   analyze_graph(scenario) (L, blind, seers, nu).
  /// @param design  design_network(scenario).
  /// @throws NumericalError (error coordinates only) if a regulator equation is singular.
  ClosedLoopSystem(const Scenario& scenario, const GraphAnalysis& graph, const NetworkDesign& design,
                   Coordinates coords);

  /// A loop from an assembly made by a law's factory (robust_loop_assembly,
  /// feedforward_loop_assembly); loop_factory.hpp's assemble_loop chooses the factory.
  /// @throws std::invalid_argument if scenario, graph and design disagree on the number of drones.
  /// @throws NumericalError (error coordinates only) if a regulator equation is singular.
  ClosedLoopSystem(const Scenario& scenario, const GraphAnalysis& graph, const NetworkDesign& design,
                   LoopAssembly assembly);

  /// The same loops on shared stages: the loop holds these objects, no copies.
  /// @throws std::invalid_argument if a pointer is null or the stages disagree on the number of drones.
  /// @throws NumericalError (error coordinates only) if a regulator equation is singular.
  ClosedLoopSystem(std::shared_ptr<const Scenario> scenario, std::shared_ptr<const GraphAnalysis> graph,
                   std::shared_ptr<const NetworkDesign> design, Coordinates coords);
  ClosedLoopSystem(std::shared_ptr<const Scenario> scenario, std::shared_ptr<const GraphAnalysis> graph,
                   std::shared_ptr<const NetworkDesign> design, LoopAssembly assembly);

  /// The stages the loop was assembled from (shared; never null).
  const std::shared_ptr<const Scenario>& scenario() const { return scenario_; }
  const std::shared_ptr<const GraphAnalysis>& graph() const { return graph_; }
  const std::shared_ptr<const NetworkDesign>& design() const { return design_; }

  Coordinates coordinates() const { return layout_.coords; }
  Controller controller() const { return controller_; }
  Eigen::Index dim() const { return layout_.dim; }
  /// dim x dim, compressed, CSR, exact zeros pruned.
  const SparseMatrixCSR& A() const { return A_; }
  const StateLayout& layout() const { return layout_; }
  const StateLayout& physical_layout() const { return physical_layout_; }
  /// The physical A (the same object as A() in physical coordinates).
  const SparseMatrixCSR& physical_A() const;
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
  // Shared with the caller (or the loop's own copies): the system owns what it refers to.
  std::shared_ptr<const Scenario> scenario_;
  std::shared_ptr<const GraphAnalysis> graph_;
  std::shared_ptr<const NetworkDesign> design_;
  StateLayout layout_, physical_layout_;
  SparseMatrixCSR A_;
  mutable std::optional<SparseMatrixCSR> physical_A_;
  OutputMatrices outputs_;
  Eigen::VectorXd x0_physical_;
  Eigen::Vector3d bias_;
  mutable std::optional<ErrorCoordinateMap> map_;
  Controller controller_{Controller::robust};
};

/// The physical closed-loop matrix (model.md section 5), true dampings k_i* + w_i.
SparseMatrixCSR assemble_physical(const Scenario& scenario, const GraphAnalysis& graph,
                                 const NetworkDesign& design, const StateLayout& layout);

/// The error-coordinate matrix (model.md section 6), using Abar_c(design_i, k_i*, w_i).
SparseMatrixCSR assemble_error(const Scenario& scenario, const GraphAnalysis& graph,
                              const NetworkDesign& design, const StateLayout& layout);

/// The output maps of the physical layout.
OutputMatrices assemble_outputs(const Scenario& scenario, const GraphAnalysis& graph,
                                const NetworkDesign& design, const StateLayout& layout);

/// The scenario's initial physical state.
Eigen::VectorXd initial_physical_state(const Scenario& scenario, const NetworkDesign& design,
                                       const StateLayout& layout);


}  // namespace formpursuit
