#pragma once
/// @file
/// Saturation: the actuator limits of model.md section 12 on an assembled loop. Drone i
/// receives sat(u_ia) = max(-u_max_i, min(u_max_i, u_ia)) on every axis a instead of the
/// commanded u_ia (u_i = K_i z_i for the robust law, the feedforward law's u_i otherwise):
///     v_i' = -k_i v_i + sat(u_i).
/// In the physical loop x' = A x this is one SaturationChannel per drone and axis with a
/// finite limit: gain g = the row of u_ia in the output map, input b = e_{v_ia}, so that
///     x' = A x + sum_c b_c (sat(g_c . x) - g_c . x).
/// Anti-windup (docs/flight-loop.md), AntiWindup::observer: the observer part of the
/// internal-model controller, z_i1' = A_io z_i1 + B_i u_i + L_i (ehat_i - C_i z_i1) (the first
/// row block of eq. 29 with u_i = K_i z_i), is driven by the applied input instead,
///     z_i1' = A_io z_i1 + B_i sat(u_i) + L_i (ehat_i - C_i z_i1),
/// i.e. the channel's b also holds e_{z_i1, v_a}: z_i1 then estimates the drone as it really
/// moves, and u_i = K_i1 z_i1 + K_i2 z_i2 stops running away from it. The internal model
/// z_i2' = G_i1 z_i2 + G_i2 ehat_i is unchanged (it keeps the regulation property).

#include <Eigen/Dense>
#include <optional>
#include <vector>

#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/model/scenario.hpp"
#include "formpursuit/ode/integrate.hpp"

namespace formpursuit {

/// Every drone's u_max (m/s^2): `override` (the command line's --u-max) if given, else the
/// drone's own `u_max`, else `limits.u_max`; +inf = no limit.
std::vector<double> drone_input_limits(const Scenario& scenario, std::optional<double> override_u_max = std::nullopt);

/// True if some limit is finite.
bool any_input_limit(const std::vector<double>& limits);

/// The channels of the physical loop `system` (one per drone with a finite limit and axis,
/// drone by drone, x y z) with the anti-windup scheme's input columns.
/// @throws std::invalid_argument unless `system` is in physical coordinates and limits has a
///         (positive) entry per drone, or for AntiWindup::observer on a loop without z_i (the
///         feedforward baseline).
std::vector<SaturationChannel> saturation_channels(const ClosedLoopSystem& system, const std::vector<double>& limits,
                                                   AntiWindup scheme);

/// The saturated physical loop for make_saturated_cvode_integrator.
/// @throws as saturation_channels.
SaturatedLinearSystem saturated_system(const ClosedLoopSystem& system, const std::vector<double>& limits,
                                       AntiWindup scheme);

/// The summary's saturation metrics, fed with every output row: saturated_fraction = the share
/// of output times at which some drone's commanded |u_ia| >= u_max_i (at or beyond its limit),
/// and the last such output time.
class SaturationTracker {
 public:
  explicit SaturationTracker(std::vector<double> limits) : limits_(std::move(limits)) {}
  /// `u`: the commanded inputs (Outputs::u, 3N entries).
  void add(double t, const Eigen::Ref<const Eigen::VectorXd>& u);
  /// 0 without outputs.
  double fraction() const { return count_ ? static_cast<double>(saturated_) / static_cast<double>(count_) : 0.0; }
  /// nullopt if no output was saturated.
  std::optional<double> last_time() const { return last_; }

 private:
  std::vector<double> limits_;
  std::size_t count_{0}, saturated_{0};
  std::optional<double> last_;
};

}  // namespace formpursuit
