#pragma once
/// @file
/// Exosystem: the target generator v0' = Ups v0, r0 = Pi v0 (model.md section 2) and
/// each drone's virtual leader varpi_i = col(h_i, v0) with Ups_i, Pi_i (section 4).

#include <Eigen/Dense>

#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// J_{n+1}: the (n+1) x (n+1) upper shift (ones on the first superdiagonal), n = the target order.
/// @throws std::invalid_argument if n < 0.
Eigen::MatrixXd shift_matrix(int n);

/// Ups = J_{n+1} kron I3, 3(n+1) square, derivative-major: Ups(3k + a, 3(k+1) + a) = 1.
/// @throws std::invalid_argument if order < 0.
Eigen::MatrixXd target_Ups(int order);

/// Pi = [1, 0_{1 x n}] kron I3, 3 x 3(n+1).
/// @throws std::invalid_argument if order < 0.
Eigen::MatrixXd target_Pi(int order);

/// The virtual leader of one drone: Ups_i = blockdiag(Phi_i, Ups), Pi_i = [phi_i, Pi].
struct VirtualLeader {
  Eigen::MatrixXd Ups_i;  ///< d x d, d = n_i + 3(n+1)
  Eigen::MatrixXd Pi_i;   ///< 3 x d
};

/// Builds Ups_i and Pi_i for a drone's formation and the target order. n_i is Phi's size; an
/// empty formation (Phi 0 x 0, phi 3 x 0 or 0 x 0) gives Ups_i = Ups, Pi_i = Pi.
/// @throws std::invalid_argument if Phi is not square or phi is not 3 x n_i (n_i > 0).
VirtualLeader virtual_leader(const Formation& formation, int target_order);

/// The exact target state v0(t) = expm(Ups t) v0(0) = sum_{k <= n} (Ups t)^k / k! v0(0)
/// (a finite Taylor sum: Ups^{n+1} = 0).
/// @throws std::invalid_argument if target.state0 does not have 3(n+1) entries.
Eigen::VectorXd target_state(const Target& target, double t);

/// The virtual leader's state varpi_i = col(h_i, v0) (model.md section 2) from its two parts,
/// the one stacking order every user of varpi_i shares (regulator maps X_i varpi_i, Z_i varpi_i,
/// the feedforward law's varpihat_i).
Eigen::VectorXd stack_virtual_leader(const Eigen::Ref<const Eigen::VectorXd>& h, const Eigen::Ref<const Eigen::VectorXd>& v0);

/// varpi_i(t) = col(expm(Phi_i t) h_i(0), v0(t)) of drone `index`, exactly.
/// @throws std::invalid_argument as target_state.
Eigen::VectorXd virtual_leader_state(const Scenario& scenario, std::size_t index, double t);

}  // namespace formpursuit
