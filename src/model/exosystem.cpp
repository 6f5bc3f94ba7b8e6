#include "formpursuit/model/exosystem.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <stdexcept>
#include <string>

namespace formpursuit {
namespace {

void require_order(int order, const char* where) {
  if (order < 0) {
    throw std::invalid_argument(std::string(where) + ": target order must be >= 0, got " +
                                std::to_string(order));
  }
}

/// M kron I3 for the derivative-major layout: block (i, j) of the result is M(i, j) I3.
Eigen::MatrixXd kron_I3(const Eigen::MatrixXd& M) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(3 * M.rows(), 3 * M.cols());
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    for (Eigen::Index j = 0; j < M.cols(); ++j) {
      out.block(3 * i, 3 * j, 3, 3).diagonal().setConstant(M(i, j));
    }
  }
  return out;
}

}  // namespace

Eigen::MatrixXd shift_matrix(int n) {
  if (n < 0) throw std::invalid_argument("shift_matrix: order must be >= 0, got " + std::to_string(n));
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n + 1, n + 1);
  if (n > 0) J.diagonal(1).setOnes();
  return J;
}

Eigen::MatrixXd target_Ups(int order) {
  require_order(order, "target_Ups");
  return kron_I3(shift_matrix(order));
}

Eigen::MatrixXd target_Pi(int order) {
  require_order(order, "target_Pi");
  Eigen::MatrixXd e1 = Eigen::MatrixXd::Zero(1, order + 1);
  e1(0, 0) = 1.0;
  return kron_I3(e1);
}

VirtualLeader virtual_leader(const Formation& formation, int target_order) {
  const Eigen::MatrixXd Ups = target_Ups(target_order);
  const Eigen::MatrixXd Pi = target_Pi(target_order);
  // The formation's own size is Phi's; a default-constructed phi may be 0 x 0 rather
  // than 3 x 0, so for an empty formation phi is not consulted at all.
  const Eigen::Index ni = formation.Phi.rows();
  if (formation.Phi.cols() != ni || (ni > 0 && (formation.phi.rows() != 3 || formation.phi.cols() != ni))) {
    throw std::invalid_argument("virtual_leader: expected Phi n_i x n_i and phi 3 x n_i, got Phi " +
                                std::to_string(formation.Phi.rows()) + " x " +
                                std::to_string(formation.Phi.cols()) + " and phi " +
                                std::to_string(formation.phi.rows()) + " x " +
                                std::to_string(formation.phi.cols()));
  }
  const Eigen::Index d = ni + Ups.rows();
  VirtualLeader leader;
  leader.Ups_i = Eigen::MatrixXd::Zero(d, d);
  leader.Ups_i.topLeftCorner(ni, ni) = formation.Phi;
  leader.Ups_i.bottomRightCorner(Ups.rows(), Ups.cols()) = Ups;
  leader.Pi_i = Eigen::MatrixXd::Zero(3, d);
  if (ni > 0) leader.Pi_i.leftCols(ni) = formation.phi;
  leader.Pi_i.rightCols(Pi.cols()) = Pi;
  return leader;
}

Eigen::VectorXd target_state(const Target& target, double t) {
  require_order(target.order, "target_state");
  const Eigen::MatrixXd Ups = target_Ups(target.order);
  if (target.state0.size() != Ups.rows()) {
    throw std::invalid_argument("target_state: expected a state of " + std::to_string(Ups.rows()) +
                                " entries for order " + std::to_string(target.order) + ", got " +
                                std::to_string(target.state0.size()));
  }
  // Ups^{n+1} = 0, so expm(Ups t) = sum_{k <= n} (Ups t)^k / k! exactly; the terms are
  // built recursively (term_k = Ups term_{k-1} t / k) to avoid factorials and powers.
  Eigen::VectorXd term = target.state0;
  Eigen::VectorXd sum = term;
  for (int k = 1; k <= target.order; ++k) {
    term = (Ups * term) * (t / k);
    sum += term;
  }
  return sum;
}

Eigen::VectorXd stack_virtual_leader(const Eigen::Ref<const Eigen::VectorXd>& h, const Eigen::Ref<const Eigen::VectorXd>& v0) {
  Eigen::VectorXd varpi(h.size() + v0.size());
  varpi << h, v0;
  return varpi;
}

Eigen::VectorXd virtual_leader_state(const Scenario& scenario, std::size_t index, double t) {
  const Formation& f = scenario.drones[index].formation;
  const Eigen::VectorXd h = f.order() > 0 ? Eigen::VectorXd((f.Phi * t).exp() * f.h0) : Eigen::VectorXd();
  return stack_virtual_leader(h, target_state(scenario.target, t));
}

}  // namespace formpursuit
