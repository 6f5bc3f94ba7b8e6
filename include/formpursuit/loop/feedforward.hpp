#pragma once
/// @file
/// Feedforward: the non-robust baseline of model.md section 8 (the law the paper compares
/// against in Fig. 6), in the same relative-positioning frame as the IMC protocol.
///
/// Every drone runs a target-state estimate theta_i (blind drones eq. 18; seers
/// theta_i' = Ups theta_i + mu_theta F (rhat_i - Pi theta_i)), forms varpihat_i = col(h_i, theta_i)
/// and xhat_i = col(eta_i, v_i), and applies
///
///     u_i = K_x (xhat_i - X^o varpihat_i) + U^o varpihat_i,
///     X^o = [Pi_i; Pi_i Ups_i],  U^o = Pi_i Ups_i^2 + k_i* Pi_i Ups_i
///
/// (the nominal regulator equations' closed-form solution). K_x places each axis's 2 x 2 block
/// of A_io + B_i K_x at the first two controller poles dealt to that axis. With w_i != 0 the
/// true regulator equations are no longer solved by X^o: a persistent error remains.

#include <Eigen/Dense>
#include <vector>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/loop/layout.hpp"
#include "formpursuit/design/design.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/model/exosystem.hpp"  // virtual_leader_state
#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// One drone's feedforward law.
struct FeedforwardGains {
  Eigen::MatrixXd Kx;  ///< 3 x 6, acts on col(p, v) (model.md section 1 order)
  Eigen::MatrixXd Xo;  ///< 6 x d, [Pi_i; Pi_i Ups_i]
  Eigen::MatrixXd Uo;  ///< 3 x d, Pi_i Ups_i^2 + k* Pi_i Ups_i
  /// u_i = Kx xhat_i + M varpihat_i with M = Uo - Kx Xo (3 x d).
  Eigen::MatrixXd M() const { return Uo - Kx * Xo; }
};

/// The law of drone `design` with nominal damping k_nominal.
/// @throws DesignError if an axis's first two controller poles are not closed under conjugation.
FeedforwardGains design_feedforward(const DroneDesign& design, double k_nominal);

/// The physical layout of the feedforward loop: col(x, eta, theta_1..theta_N (every drone),
/// v0, h); z blocks are present with zero size (z_dim = 0).
StateLayout feedforward_layout(const Scenario& scenario, const GraphAnalysis& graph, const NetworkDesign& design);

/// The feedforward closed-loop matrix (physical coordinates, true dampings k_i* + w_i).
SparseMatrixCSR assemble_feedforward(const Scenario& scenario, const GraphAnalysis& graph,
                                    const NetworkDesign& design, const StateLayout& layout);

/// Output maps of the feedforward layout (u from the feedforward law, the rest as the robust loop's).
OutputMatrices assemble_feedforward_outputs(const Scenario& scenario, const GraphAnalysis& graph,
                                            const NetworkDesign& design, const StateLayout& layout);

/// The feedforward loop's assembly for ClosedLoopSystem (physical coordinates: the layout has
/// theta for every drone and no z, so model.md section 6's error coordinates do not apply).
LoopAssembly feedforward_loop_assembly(const Scenario& scenario, const GraphAnalysis& graph,
                                       const NetworkDesign& design);

/// The largest real part over the feedforward loop's non-exosystem modes: every drone's
/// A_i(k_i* + w_i) + B K_x, the blind theta-error matrix, the seers' Ups - mu_theta F Pi and the
/// consensus modes (the loop is block triangular, so this is its network abscissa).
double feedforward_abscissa(const Scenario& scenario, const NetworkCertificate& certificate);

/// The steady state the baseline settles to, from the true regulator equations.
struct FeedforwardSteadyError {
  int id{0};
  Eigen::MatrixXd X;   ///< 6 x d: (A_i + B K_x) X - X Ups_i = -B M
  Eigen::MatrixXd E;   ///< 3 x d: C X - Pi_i; the steady error is E varpi_i(t)
  double residual{0.0};   ///< Frobenius norm of the Sylvester residual
  double amplitude{0.0};  ///< max over the output grid of [0, t_end] of ||E varpi_i(t)||_inf (m)
};

/// Per drone (indexed like Scenario::drones): the steady error (C X - Pi_i) varpi_i(t) predicted
/// with the true w_i, its amplitude over t in {0, dt, ..., t_end} (the scenario's simulation block).
std::vector<FeedforwardSteadyError> feedforward_steady_errors(const Scenario& scenario, const NetworkDesign& design);

}  // namespace formpursuit
