#pragma once
/// @file
/// Saturation: the actuator limits of model.md section 12 on an assembled loop. Drone i
/// receives sat(u_ia) = max(-u_max_i, min(u_max_i, u_ia)) on every axis a instead of the
/// commanded u_ia (u_i = K_i z_i for the robust law, the feedforward law's u_i otherwise):
///     v_i' = -k_i v_i + sat(u_i).
/// In the physical loop x' = A x this is one SaturationChannel per drone and axis with a
/// finite limit: gain g = the row of u_ia in the output map, input b = e_{v_ia}, so that
///     x' = A x + sum_c b_c (sat(g_c . x) - g_c . x).
/// Anti-windup (docs/flight-loop.md), AntiWindup::observer: the controller is fed back the
/// difference between the applied and the commanded input (the observer form of Astrom and
/// Rundqwist),
///     z_i' = Gc_i z_i + Gin_i ehat_i + Lambda_i (sat(u_i) - u_i),
/// with Lambda_i = blockdiag over the axes of the column Lambda_ia that places
/// eig(Gc_ia - Lambda_ia K_ia) at the axis's own controller poles (Gc_ia, K_ia: the axis's
/// (2 + m) states of z_i, model.md section 5). While axis a is saturated its controller then
/// runs as z' = (Gc - Lambda K) z + Gin ehat + Lambda s u_max: stable, so z_i (the internal
/// model included) cannot wind up; unsaturated, the law is eq. 29 exactly.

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
/// @param design  the loop's design (Gc_i, K_i and the dealt controller poles, for the scheme).
/// @throws std::invalid_argument unless `system` is in physical coordinates and limits has a
///         (positive) entry per drone, or for AntiWindup::observer on a loop without z_i (the
///         feedforward baseline).
/// @throws DesignError if an anti-windup placement fails (place_single_input).
std::vector<SaturationChannel> saturation_channels(const ClosedLoopSystem& system, const NetworkDesign& design,
                                                   const std::vector<double>& limits, AntiWindup scheme);

/// Lambda_ia of AntiWindup::observer for one drone (6 + 3m rows, one column per axis).
/// @throws DesignError if a placement fails.
Eigen::MatrixXd anti_windup_gain(const DroneDesign& design);

/// The saturated physical loop for make_saturated_cvode_integrator.
/// @throws as saturation_channels.
SaturatedLinearSystem saturated_system(const ClosedLoopSystem& system, const NetworkDesign& design,
                                       const std::vector<double>& limits, AntiWindup scheme);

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
