#pragma once
/// @file
/// Lag certificate (model.md section 12): per drone the largest inner-loop lag the local loop
/// tolerates, tau_max, and the robustness set at the scenario's lag, W_i(tau).
///
/// tau_max. Abar_ci(w_i, tau) = N_i(w_i) + s D_i with s = 1/tau (design/lag.hpp) is affine in
/// s, and per axis D_i has rank one. An eigenvalue can reach the imaginary axis only at the
/// real generalised eigenvalues s of the pencils of imaginary_axis_crossings
/// (numerics/affine_family.hpp, the routine W_i is computed with). Between consecutive cuts
/// Hurwitz-ness is constant; as s -> inf (tau -> 0) the spectrum tends to sigma(Abar_ci(w_i))
/// plus three eigenvalues near -s. So: test one point above the largest cut (the small-lag
/// piece; not Hurwitz there means Abar_ci(w_i) itself is not, tau_max = 0), then walk the
/// pieces downwards; the first piece that is not Hurwitz has the cut above it as 1/tau_max.
/// If every piece down to s = 0 is Hurwitz, tau_max is unbounded (+inf). (s = 0 itself,
/// tau = inf, has the a rows zero: three eigenvalues 0, excluded.)

#include <limits>
#include <vector>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/certify/robustness.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// The lag margin of one drone's local loop at its w_i.
struct LagMargin {
  /// s: Abar_ci(w_i, tau) is Hurwitz for every 0 < tau < tau_max and not just above it;
  /// +inf when no lag destabilises it; 0 when Abar_ci(w_i) is not Hurwitz to begin with.
  double tau_max{std::numeric_limits<double>::infinity()};
  std::vector<double> cuts;  ///< the candidate crossings in s = 1/tau > 0, ascending, clustered
  bool unbounded() const { return tau_max == std::numeric_limits<double>::infinity(); }
};

/// tau_max of drone design `design` at damping k* + w (method above).
/// @throws NumericalError from the eigenvalue routines.
LagMargin lag_margin(const DroneDesign& design, double k_nominal, double w);

/// One drone's lag facts for `analyze`.
struct DroneLag {
  int id{0};
  double tau{0.0};       ///< the scenario's tau_i (model/lag.hpp)
  LagMargin margin;      ///< tau_max at the drone's w_i
  RobustnessSet set;     ///< W_i(tau_i) (W_i when tau_i = 0) on RobustnessOptions{}'s range
};

/// Every drone's DroneLag (indexed like Scenario::drones), from the certificate's design.
/// @throws NumericalError from the eigenvalue routines.
std::vector<DroneLag> certify_lag(const Scenario& scenario, const NetworkCertificate& certificate,
                                  const RobustnessOptions& options = {});

}  // namespace formpursuit
