#pragma once
/// @file
/// Unreliable links, delays and sensor noise in the sampled-data law (model.md sections 11
/// and 12; docs/sampled-data.md sections 5-7).
///
/// At every sample k drone j sends the message m_j(k) = (eta_j(k), rhat_j(k)); drone i measures
/// p_j - p_i (and a seer p_i - r0) itself. With a delay of d samples, loss (policy omit:
/// delta_ij(k) = 0 on loss, 1 otherwise) and noise n:
///     eta_i(k+1)   = eta_i(k) + T [ v_i(k) + n_v,i(k) + mu_eta sum_j a_ij delta_ij(k)
///                                   (eta_j(k-d) - eta_i(k) - (p_j(k) - p_i(k) + n_e(k))) ]
///     theta_i(k+1) = theta_i(k) + T [ Ups theta_i(k) + mu_theta F sum_j a_ij delta_ij(k)
///                                     (rhat_j(k-d) - Pi theta_i(k)) ]                  (blind i)
/// with rhat_j = eta_j - (p_j - r0 + n_j) for a seer j (its noisy target measurement, also in
/// its own ehat_j = e_j + n_j of the IMC law) and Pi theta_j for a blind one; k - d < 0 means
/// k = 0. Policy hold: on loss, i uses the last message delivered on that link (delta = 1).
///
/// The run is propagated exactly, sample by sample: s(k+1) = Ad s(k) + c(k), where Ad is the
/// lossless transition (sampled_transition) and c(k) changes only the rows of eta_i, theta_i
/// (and a seer's z_i under noise) by the difference between the realised and the nominal
/// terms of sample k. When nothing is lost, delayed or noisy, c(k) = 0 is not even added, so
/// such a run is the lossless sampled run bit for bit.
///
/// Without loss (and without noise) the delayed loop is LTI once the d past messages of every
/// drone are states; its spectral radius rho(T, d) (exosystem and consensus-neutral modes
/// excluded) and the delay margin d_max(T) are computed here.

#include <Eigen/Dense>
#include <cstdint>
#include <memory>
#include <optional>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/model/unreliable.hpp"
#include "formpursuit/ode/integrate.hpp"

namespace formpursuit {

/// Link e's message at sample k is lost iff U(seed, k, 1 + e, 0) < loss (model.md section 11;
/// U = counter_uniform). Loss 0 never loses, loss 1 always does.
bool link_lost(const LinkSettings& links, std::uint64_t k, std::size_t edge);

/// The noise streams of the counter generator (docs/sampled-data.md section 6), with E edges
/// and N drones: link e's relative-position noise is stream 1 + e, seer i's target measurement
/// 1 + E + i, drone i's velocity 1 + E + N + i (i the drone's index in Scenario::drones). Axis a
/// of sample k is box_muller(U(seed, k, stream, 2a), U(seed, k, stream, 2a + 1)) times sigma.
std::uint64_t link_noise_stream(std::size_t edge);
std::uint64_t seer_noise_stream(std::size_t edges, std::size_t drone);
std::uint64_t velocity_noise_stream(std::size_t edges, std::size_t drones, std::size_t drone);
/// A standard normal 3-vector of (seed, k, stream): axis a from counters 2a and 2a + 1.
Eigen::Vector3d noise_normal3(std::uint64_t seed, std::uint64_t k, std::uint64_t stream);

/// The sampled loop with unreliable links and noise as an Integrator (name
/// "sampled-exact-links"): the exact transition stepped sample by sample with the realised
/// losses, delays and draws of each sample; rows between samples are expm(hold tau) s(k) as in
/// make_sampled_integrator. Sample k counts from times[0]. Dense (the lossless Ad).
///
/// Actuator limits (`saturation`: sampled_saturation_channels, model.md section 12): the
/// realised held input u(k) = K_i z_i(k) (z_i carries the noise and losses of the past samples)
/// is clipped per axis, sat(u) = max(-u_max_i, min(u_max_i, u)); it is still constant over the
/// period, so the exact step stays affine:
///     s(k+1) = Ad s(k) + c(k) + (Gamma(T) Bf + J) (sat(u(k)) - u(k)),
///     Gamma(tau) Bf = int_0^tau expm(hold s) ds Bf = the top-right block of expm([[hold, Bf], [0, 0]] tau),
/// Bf the channels' flow inputs (e_{v_ia}; e_{a_ia} / tau_i with a lag, whose input is sat(u))
/// and J their jumps of the update (the sampled anti-windup term Lambda_d; none without it).
/// An output at kT + tau is expm(hold tau) s(k) + Gamma(tau) Bf (sat(u(k)) - u(k)). A sample
/// where nothing clips adds nothing: a limit that never binds is the unlimited run bit for bit.
/// @throws std::invalid_argument unless the system is the robust loop in physical coordinates,
///         every limit is positive and finite and every gain reads discrete states only.
std::unique_ptr<Integrator> make_unreliable_sampled_integrator(const Scenario& scenario, const NetworkDesign& design,
                                                               const ClosedLoopSystem& system, double T,
                                                               const LinkSettings& links, const NoiseSettings& noise,
                                                               std::vector<SaturationChannel> saturation = {});

/// The lifted one-sample map of the delayed, lossless loop: col(s, m(k-1), ..., m(k-d)) with
/// m(k) = col over drones of (eta_j(k), rhat_j(k)) (6 per drone); d = 0 gives Ad itself.
/// Dense, (n + 6 N d) square.
Eigen::MatrixXd delayed_sampled_transition(const Scenario& scenario, const NetworkDesign& design,
                                           const ClosedLoopSystem& system, double T, long d);

/// rho(T, d): the spectral radius of delayed_sampled_transition without the exosystem's modes
/// (the target and formation states are a source block, removed as a principal submatrix) and
/// without the consensus-neutral eigenvalue 1 (its three eigenvectors, one per axis, are known:
/// every eta_i, every blind theta_i's position entries and every buffered message shifted by the
/// same unit on that axis; removed by Wielandt deflation M - V (V^T V)^-1 V^T, which keeps every
/// other eigenvalue). At d = 0 this is sampled_stability's spectral radius.
double delayed_sampled_radius(const Scenario& scenario, const NetworkDesign& design, const ClosedLoopSystem& system,
                              double T, long d);

/// The delay margin of analyze --sample-period T.
struct DelayMargin {
  double T{0.0};
  long delay_samples{0};          ///< the scenario's links.delay_samples d
  double radius{0.0};             ///< rho(T, d)
  double radius_undelayed{0.0};   ///< rho(T, 0)
  /// The graph has no cycle: messages only feed downstream, the lifted loop is block
  /// triangular in a topological order of the drones with each drone's own block independent
  /// of d (its message buffer is a nilpotent shift it does not read back), so
  /// rho(T, d) = rho(T, 0) for every d and the margin is unbounded (no search).
  bool acyclic{false};
  /// The largest d with rho(T, d') < 1 for every d' <= d; -1 if rho(T, 0) >= 1 already;
  /// nullopt when unbounded (acyclic, and rho(T, 0) < 1) or not reached by `search_limit`.
  std::optional<long> d_max;
  bool search_exhausted{false};   ///< rho < 1 up to search_limit (cyclic graph): d_max >= search_limit
  long search_limit{0};
  bool unbounded() const { return acyclic && radius_undelayed < 1.0; }
};

/// rho(T, d) at the scenario's d and the margin d_max(T): on an acyclic graph unbounded by
/// structure; otherwise the scan d = 1, 2, ... until rho >= 1, up to the largest d whose lifted
/// dimension n + 6 N d stays within `dense_limit` (3000) states.
DelayMargin delay_margin(const Scenario& scenario, const NetworkCertificate& certificate, double T, long d,
                         Eigen::Index dense_limit = 3000);

}  // namespace formpursuit
