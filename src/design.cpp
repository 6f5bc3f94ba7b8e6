#include "formpursuit/design.hpp"

#include <sstream>
#include <unsupported/Eigen/KroneckerProduct>

#include "formpursuit/errors.hpp"

namespace formpursuit {
namespace {

constexpr int kAxes = 3;

// Per-axis blocks of model.md section 1: a = [[0, 1], [0, -k]], b = e_2, c = e_1^T.
Eigen::Matrix2d axis_A(double k) { return (Eigen::Matrix2d() << 0.0, 1.0, 0.0, -k).finished(); }
const Eigen::Vector2d kAxisB(0.0, 1.0);
const Eigen::RowVector2d kAxisC(1.0, 0.0);

// The augmented per-axis plant [[a_o, 0], [g2 c, g1]], input [b; 0] (model.md section 5).
Eigen::MatrixXd augmented_axis_A(double k_nominal, const InternalModel& im) {
  const int n = 2 + im.m;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  A.topLeftCorner<2, 2>() = axis_A(k_nominal);
  A.block(2, 0, im.m, 2) = im.g2 * kAxisC;
  A.bottomRightCorner(im.m, im.m) = im.g1;
  return A;
}

// The pole list the drone uses, checked for the count its internal model needs.
std::array<PoleList, 3> dealt_poles(const PoleSpec& spec, int per_axis, const std::string& path,
                                    const std::string& why) {
  const auto needed = static_cast<std::size_t>(kAxes * per_axis);
  if (spec.size() != needed || (spec.per_axis && (spec.axes[0].size() != spec.axes[1].size() ||
                                                  spec.axes[1].size() != spec.axes[2].size()))) {
    std::ostringstream os;
    os << "expected " << needed << " poles (" << per_axis << " per axis: " << why << "), got " << spec.size();
    throw ScenarioError(path, os.str());
  }
  return deal_poles(spec, per_axis, path);
}

std::string pole_path(const Scenario& s, std::size_t index, const char* key) {
  const Drone& d = s.drones[index];
  return d.design ? d.json_path() + ".design." + key : std::string("design.") + key;
}

}  // namespace

Eigen::MatrixXd drone_A(double k) { return Eigen::kroneckerProduct(axis_A(k), Eigen::Matrix3d::Identity()); }
Eigen::MatrixXd drone_B() {
  return Eigen::kroneckerProduct(Eigen::MatrixXd(kAxisB), Eigen::Matrix3d::Identity());
}
Eigen::MatrixXd drone_C() {
  return Eigen::kroneckerProduct(Eigen::MatrixXd(kAxisC), Eigen::Matrix3d::Identity());
}

DroneDesign design_drone(const Scenario& scenario, std::size_t index) {
  const Drone& drone = scenario.drones[index];
  DroneDesign d;
  d.id = drone.id;
  d.leader = virtual_leader(drone.formation, scenario.target.order);
  d.imodel = internal_model(drone.formation.Phi, scenario.target.order);
  const int m = d.imodel.m;
  const DesignSpec& spec = scenario.design_for(index);
  {
    std::ostringstream why;
    why << "2 + m with m = " << m << ", the degree of the minimal polynomial of Ups_i";
    if (!drone.design)
      why << "; a drone whose minimal polynomial differs from the others needs its own \"design\" block in "
          << drone.json_path();
    d.controller_poles = dealt_poles(spec.controller_poles, 2 + m, pole_path(scenario, index, "controller_poles"), why.str());
  }
  d.observer_poles = dealt_poles(spec.observer_poles, 2, pole_path(scenario, index, "observer_poles"),
                                 "the observer of each axis has order 2");

  const Eigen::MatrixXd A_aug = augmented_axis_A(drone.k_nominal, d.imodel);
  Eigen::VectorXd b_aug = Eigen::VectorXd::Zero(2 + m);
  b_aug(1) = 1.0;
  d.K = Eigen::MatrixXd::Zero(kAxes, 6 + kAxes * m);
  d.L = Eigen::MatrixXd::Zero(6, kAxes);
  for (int a = 0; a < kAxes; ++a) {
    const Eigen::RowVectorXd k = place_single_input(A_aug, b_aug, d.controller_poles[static_cast<std::size_t>(a)]);
    d.K(a, a) = k(0);
    d.K(a, 3 + a) = k(1);
    d.K.block(a, 6 + a * m, 1, m) = k.tail(m);
    // Observer by duality: eig(a_o^T + c^T k) = eig(a_o + k^T c), so l = -k^T.
    const Eigen::RowVectorXd l = place_single_input(axis_A(drone.k_nominal).transpose(), kAxisC.transpose(),
                                                    d.observer_poles[static_cast<std::size_t>(a)]);
    d.L(a, a) = -l(0);
    d.L(3 + a, a) = -l(1);
  }
  d.A_nominal = drone_A(drone.k_nominal);
  const Eigen::MatrixXd B = drone_B(), C = drone_C();
  const int nz = 6 + kAxes * m;
  d.Gc = Eigen::MatrixXd::Zero(nz, nz);
  d.Gc.topLeftCorner(6, 6) = d.A_nominal + B * d.K.leftCols(6) - d.L * C;
  d.Gc.topRightCorner(6, kAxes * m) = B * d.K.rightCols(kAxes * m);
  d.Gc.bottomRightCorner(kAxes * m, kAxes * m) = d.imodel.G1;
  d.Gin = Eigen::MatrixXd::Zero(nz, kAxes);
  d.Gin.topRows(6) = d.L;
  d.Gin.bottomRows(kAxes * m) = d.imodel.G2;
  return d;
}

NetworkDesign design_network(const Scenario& scenario) {
  NetworkDesign net;
  net.riccati = solve_target_riccati(scenario.target.order);
  net.drones.reserve(scenario.drones.size());
  for (std::size_t i = 0; i < scenario.drones.size(); ++i) {
    net.drones.push_back(design_drone(scenario, i));
    const auto nz = net.drones.back().controller_dim();
    if (!scenario.z.per_drone.empty() && scenario.z.per_drone[i].size() != nz) {
      std::ostringstream os;
      os << "expected " << nz << " entries for " << scenario.drones[i].json_path()
         << " (z_i = col(z_i1, z_i2) has 6 + 3 m entries, m = " << net.drones.back().imodel.m << "), got "
         << scenario.z.per_drone[i].size();
      throw ScenarioError("initial.z[" + std::to_string(scenario.drones[i].file_index) + "]", os.str());
    }
  }
  return net;
}

}  // namespace formpursuit
