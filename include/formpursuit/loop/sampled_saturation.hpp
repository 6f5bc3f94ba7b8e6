#pragma once
/// @file
/// Actuator limits in the sampled-data law (model.md sections 9 and 12; docs/flight-loop.md
/// sections 1-2): the held input u(k) = K_i z_i(k) is clipped per axis at drone i's u_max_i,
/// and, with AntiWindup::observer, the controller's discrete update is conditioned on the
/// applied input.
///
/// Over one period the drone receives the constant sat(u(k)), so the continuous part of the
/// loop gets the constant forcing b (sat(u(k)) - u(k)) (b = e_{v_ia}, or e_{a_ia} / tau_i with
/// a lag: saturation_channels' flow input). The sampled observer scheme is the zero-order-hold
/// discretisation of the continuous one, z' = Gc z + Gin ehat + Lambda (sat(u) - u), with
/// ehat(k) and sat(u(k)) - u(k) both held over the period:
///     z_i(k+1) = Gc_d z_i(k) + Gin_d ehat_i(k) + Lambda_d (sat(u_i(k)) - u_i(k)),
///     [[Gc_d, Lambda_d], [0, I]] = expm([[Gc_i, Lambda_i], [0, 0]] T),
/// i.e. Lambda_d = int_0^T expm(Gc_i s) ds Lambda_i (Gin_d is the same integral times Gin_i,
/// model.md section 9). Lambda_d -> T Lambda_i as T -> 0, so the sampled scheme tends to the
/// continuous one; unsaturated, sat(u) - u = 0 and the update is the sampled law's exactly.

#include <Eigen/Dense>
#include <vector>

#include "formpursuit/design/design.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/model/scenario.hpp"
#include "formpursuit/ode/integrate.hpp"

namespace formpursuit {

/// Lambda_d of one drone ((6 + 3m) x 3): the top-right block of expm([[Gc, Lambda], [0, 0]] T),
/// Lambda = anti_windup_gain(design).
/// @throws DesignError if the anti-windup placement fails.
Eigen::MatrixXd sampled_anti_windup_gain(const DroneDesign& design, double T);

/// The channels of the sampled law (SampledLinearSystem::saturation): saturation_channels'
/// gains (u_ia reads z_i only, so it is constant over a period) and flow inputs, and with
/// AntiWindup::observer the entries (z_i's states, Lambda_d's column of axis a): an input entry
/// at a discrete state is a jump of the update, x_j(k+1) += b (sat(u(k)) - u(k)).
/// @throws std::invalid_argument as saturation_channels, or unless T > 0 is finite.
/// @throws DesignError if an anti-windup placement fails.
std::vector<SaturationChannel> sampled_saturation_channels(const ClosedLoopSystem& system, const NetworkDesign& design,
                                                           const std::vector<double>& limits, AntiWindup scheme,
                                                           double T);

}  // namespace formpursuit
