#pragma once
/// @file
/// The local closed loop with an inner-loop lag (model.md section 12): Abar_ci(w, tau).
///
/// With tau > 0 the drone receives the lagged acceleration a_i, tau a_i' = u_i - a_i,
/// u_i = K_i z_i, and v_i' = -k_i v_i + a_i; the controller (observer and internal model) is
/// unchanged: its observer still models the drone as driven by its own u_i = K_i z_i. In the
/// order delta_i = col(x_i (6), z_i (6 + 3m), a_i (3)),
///
///     Abar_ci(w, tau) = [[A_i(k* + w), 0,            B_i     ],
///                        [Gin_i C_i,   Gc_i,         0       ],
///                        [0,           K_i / tau,   -I3 / tau]],     ((15 + 3m) square)
///
/// where the z rows are exactly those of Abar_ci(w) (section 6). It is affine in w (the same
/// -I3 in the velocity rows as without lag) and affine in s = 1/tau:
///     Abar_ci(w, tau) = N_i(w) + (1/tau) D_i,   D_i = [[0, 0, 0], [0, 0, 0], [0, K_i, -I3]],
/// N_i(w) being Abar_ci(w, tau) with the a rows zeroed. Per axis D_i has rank one (the a_ia
/// row), so the characteristic polynomial of each axis block is affine in 1/tau, and the
/// values of tau at which an eigenvalue crosses the imaginary axis are the real generalised
/// eigenvalues of a pencil, found by the same routine as W_i (numerics/affine_family.hpp).
/// As tau -> 0 the three fast eigenvalues go to -1/tau and the others to sigma(Abar_ci(w))
/// (singular perturbation), so Abar_ci(w, tau) -> Abar_ci(w) in spectrum.
///
/// tau = 0 means no lag: every function below then returns the section-6 object unchanged.

#include <Eigen/Dense>

#include "formpursuit/design/design.hpp"

namespace formpursuit {

/// Abar_ci(w, tau) above ((15 + 3m) square); Abar_c(design, k_nominal, w) ((12 + 3m)) for tau = 0.
/// @throws std::invalid_argument for a negative or non-finite tau.
Eigen::MatrixXd Abar_c_lag(const DroneDesign& design, double k_nominal, double w, double tau);

/// d Abar_ci(w, tau) / d w: -I3 in the velocity rows and columns (the size of Abar_c_lag).
Eigen::MatrixXd Abar_c_lag_derivative(const DroneDesign& design, double tau);

/// D_i = tau (Abar_ci(w, tau) - N_i(w)): the a rows [0, K_i, -I3], (15 + 3m) square.
Eigen::MatrixXd lag_inverse_tau_term(const DroneDesign& design);

/// The number of lag states of a drone with lag tau: 3 if tau > 0, else 0.
inline int lag_states(double tau) { return tau > 0.0 ? 3 : 0; }

}  // namespace formpursuit
