#pragma once
/// @file
/// Robustness: the exact robustness sets W_i = { w : Abar_ci(w) Hurwitz } of model.md
/// section 6 and the network abscissa at new parameter values (sweeps, Monte Carlo).
///
/// Abar_ci(w) = A0 + w E is affine in w, and it splits into three decoupled per-axis blocks of
/// size 4 + m (x, y, z), each again affine: A_a(w) = A0_a + w E_a. An eigenvalue of A_a(w) can
/// reach the imaginary axis only where
///   - det(A0_a + w E_a) = 0 (a real eigenvalue through 0): the real finite generalised
///     eigenvalues of the pencil (A0_a, -E_a), or
///   - A_a(w) has eigenvalues l, -l (a pair +-j omega): then the Kronecker sum
///     A_a(w) (+) A_a(w) = (A0_a (+) A0_a) + w (E_a (+) E_a), X (+) X = X kron I + I kron X,
///     whose eigenvalues are l_i + l_j, is singular: the real finite generalised eigenvalues of
///     (A0_a (+) A0_a, -(E_a (+) E_a)).
/// (imaginary_axis_crossings, numerics/affine_family.hpp). These finitely many "cuts" split the
/// w axis into pieces on each of which Hurwitz-ness is constant (eigenvalues move
/// continuously), so one test point per piece decides the piece: no interval can be missed,
/// however thin (docs/robustness.md).

#include <Eigen/Dense>
#include <complex>
#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/design/design.hpp"
#include "formpursuit/numerics/affine_family.hpp"
#include "formpursuit/numerics/spectral.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// Indices of axis `axis` (0 = x, 1 = y, 2 = z) in Abar_ci, (12 + 3m) square: x_i position
/// `axis`, x_i velocity 3 + axis, z_i1 position 6 + axis, z_i1 velocity 9 + axis and the
/// internal-model states 12 + axis m, ..., 12 + axis m + m - 1 (model.md section 5 layouts).
/// With `lag` (Abar_ci(w, tau), design/lag.hpp, (15 + 3m) square) also the lag state a_ia,
/// 12 + 3m + axis.
/// @throws std::invalid_argument if axis is not 0, 1 or 2 or m < 0.
std::vector<Eigen::Index> axis_indices(int m, int axis, bool lag = false);

/// M(indices, indices).
Eigen::MatrixXd principal_submatrix(const Eigen::Ref<const Eigen::MatrixXd>& M,
                                    const std::vector<Eigen::Index>& indices);

/// The per-axis blocks of Abar_ci(w) = Abar_c(design, k_nominal, w): three families of size
/// 4 + m. If a future design couples the axes (an entry outside the blocks is nonzero), the
/// whole matrix is returned as one block instead, so the result is never wrong, only slower.
/// With a lag tau > 0 the blocks are those of Abar_ci(w, tau) (design/lag.hpp), of size 5 + m.
std::vector<AffineFamily> drone_axis_blocks(const DroneDesign& design, double k_nominal, double tau = 0.0);

/// The per-axis blocks (axis_indices) of any affine family A0 + s E on Abar_ci's states (with
/// the lag states if `lag`); the whole family as one block if an entry couples two axes.
std::vector<AffineFamily> split_axis_blocks(const Eigen::MatrixXd& A0, const Eigen::MatrixXd& E, int m, bool lag);

/// The evaluator of Abar_ci(w) (Abar_ci(w, tau) with a lag) for drone design `design`
/// (drone_axis_blocks). Its robustness_set is W_i, or W_i(tau) with a lag.
AbscissaEvaluator drone_abscissa_evaluator(const DroneDesign& design, double k_nominal, double tau = 0.0);

/// One interval of a robustness set, inside the search range [w_min, w_max].
struct RobustInterval {
  double lo{0.0};           ///< w_min if cut by the search edge, else polished to the tolerance
  double hi{0.0};
  double margin{0.0};       ///< max over [lo, hi] of -abscissa (> 0)
  double w_at_margin{0.0};  ///< where that maximum is attained
  bool lo_at_edge{false};   ///< lo is w_min (the set may continue below)
  bool hi_at_edge{false};
};

struct RobustnessOptions {
  double w_min{-100.0};
  double w_max{100.0};
  /// Polished endpoints are within this distance of the true boundary (absolute).
  double endpoint_tolerance{1e-10};
  /// Samples per interval for the margin search, before the local golden-section refinement.
  int margin_samples{512};
};

/// W = { w in [w_min, w_max] : family Hurwitz } as a union of disjoint intervals.
struct RobustnessSet {
  double w_min{0.0};
  double w_max{0.0};
  std::vector<double> cuts;  ///< the crossings inside (w_min, w_max), clustered
  std::vector<RobustInterval> intervals;  ///< ascending
  /// True if w lies in one of the intervals (closed, as reported).
  bool contains(double w) const;
};

/// The robustness set of `evaluator` on [options.w_min, options.w_max].
///
/// Method: cuts = imaginary_axis_crossings of every block inside the range (cuts closer than
/// 1e-11 (1 + |w|) are merged: they are one crossing found twice); each piece between
/// consecutive cuts is tested at its midpoint; adjacent Hurwitz pieces merge (a cut where the
/// abscissa touches 0 without crossing); each endpoint that is a cut is polished by bisection
/// on the sign of the abscissa to options.endpoint_tolerance, keeping the Hurwitz side (every
/// reported endpoint is itself a Hurwitz point); an interval narrower than the tolerance or
/// with a margin indistinguishable from rounding is dropped, two intervals whose gap is below
/// the tolerance merge (a touching point). The margin is found by dense sampling and a
/// golden-section refinement around the best sample (the abscissa is not unimodal).
/// @throws UsageError if the range is not finite with w_min < w_max.
/// @throws NumericalError from the eigenvalue routines.
RobustnessSet robustness_set(const AbscissaEvaluator& evaluator, const RobustnessOptions& options = {});

/// Everything needed to evaluate the network abscissa at new w_i, mu_eta, mu_theta: the graph
/// (assumptions checked), the nominal design (kept: only w changes Abar_ci, and mu_eta,
/// mu_theta change only the network terms) and one evaluator per drone.
struct NetworkModel {
  Scenario scenario;
  GraphAnalysis graph;
  NetworkDesign design;
  std::vector<AbscissaEvaluator> drones;  ///< indexed like Scenario::drones; of Abar_ci(w, tau_i) with a lag
  double mu_theta_bound{0.0};             ///< sufficient bound 1 / delta(L1)
  double mu_theta_threshold{0.0};         ///< exact threshold (mu_theta_threshold)
  /// The certificate's nominal part (certify_nominal: Abar_ci(0)'s eigenvalues and placement
  /// error per drone, the mu_theta threshold), computed once for every sample's certificate
  /// (certify_network's overload that takes it: `--simulate` of sweep and montecarlo).
  NominalCertificate nominal;
  std::size_t size() const { return drones.size(); }
};

/// Prepares the model. Only the nominal design must be feasible; a w_i outside W_i or a
/// mu_theta below the threshold is a finding of the later evaluations, not an error.
/// @throws ScenarioError for invalid pole lists (design_network).
/// @throws DesignError if an assumption fails, a placement is infeasible or some Abar_ci(0)
///         is not Hurwitz.
NetworkModel prepare_network_model(const Scenario& scenario);

/// The same from a certificate of `scenario` (certify_network): its graph, design and
/// mu_theta threshold are reused, nothing is designed again. Equal to
/// prepare_network_model(scenario) for every scenario certify_network accepts.
/// @throws DesignError if some Abar_ci(0) is not Hurwitz by the evaluator (certify_network has
///         checked it with the general eigensolver already).
NetworkModel prepare_network_model(const Scenario& scenario, const NetworkCertificate& certificate);

/// The contract's network abscissa, assembled block by block like certify_network.
struct NetworkAbscissa {
  std::vector<double> drones;  ///< abscissa of Abar_ci(w_i), indexed like Scenario::drones
  double theta_error{0.0};     ///< of I kron Ups - mu_theta L1 kron F Pi (-inf without blind drones)
  double consensus{0.0};       ///< -mu_eta * smallest real part of the nonzero eigenvalues of L
  double network{0.0};         ///< the largest of all of the above
  bool stable() const { return is_hurwitz(network); }
};

/// Abscissa of the theta-error matrix at mu_theta (theta_error_abscissa on the model's graph).
double model_theta_error_abscissa(const NetworkModel& model, double mu_theta);
/// -mu_eta * (smallest real part of L's nonzero eigenvalues); -inf when L has none (one drone).
double model_consensus_abscissa(const NetworkModel& model, double mu_eta);

/// Combines per-drone abscissas with the two network terms.
NetworkAbscissa combine_network_abscissa(std::vector<double> drone_abscissas, double theta_error, double consensus);

/// The network abscissa at w (one value per drone, like Scenario::drones), mu_eta, mu_theta.
/// @throws std::invalid_argument if w has the wrong size.
NetworkAbscissa network_abscissa(const NetworkModel& model, std::span<const double> w, double mu_eta,
                                 double mu_theta);

/// The scenario with new parameter values (w one per drone, like Scenario::drones).
Scenario with_parameters(const Scenario& scenario, std::span<const double> w, double mu_eta, double mu_theta);


}  // namespace formpursuit
