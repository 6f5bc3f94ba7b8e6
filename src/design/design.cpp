#include "formpursuit/design/design.hpp"

#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <unordered_map>
#include <unsupported/Eigen/KroneckerProduct>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"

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
  if (spec.per_axis) {
    // Per axis the total may be right with the axes wrong (3/1/2 for 2 each): name each axis.
    const auto want = static_cast<std::size_t>(per_axis);
    if (spec.axes[0].size() != want || spec.axes[1].size() != want || spec.axes[2].size() != want) {
      std::ostringstream os;
      os << "expected " << per_axis << " poles on each axis (" << why << "), got";
      for (int a = 0; a < kAxes; ++a) {
        const std::size_t got = spec.axes[static_cast<std::size_t>(a)].size();
        os << (a == 0 ? " " : ", ") << kAxisName[a] << ": " << got << (got == want ? "" : got < want ? " (too few)" : " (too many)");
      }
      throw ScenarioError(path, os.str());
    }
  }
  if (spec.size() != needed) {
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

/// One axis's placement; a DesignError of place_single_input is rethrown naming the drone (its
/// JSON path with the id), the axis, the pole list and k_i*, which is what makes an
/// otherwise well-posed placement ill-conditioned (observer gains grow like k_i*^2).
template <class Place>
Eigen::RowVectorXd place_axis(const Drone& drone, const std::string& poles_path, int axis, const char* what,
                              Place&& place) {
  try {
    return place();
  } catch (const DesignError& e) {
    throw DesignError(drone.json_path() + ": cannot place the " + what + " poles of axis " + kAxisName[axis] + " (" +
                      poles_path + ", k_nominal = " + format_shortest(drone.k_nominal) + "): " + e.what());
  }
}

// The exact bytes of everything design_drone reads, apart from the drone's id (and the JSON
// paths, which only appear in error messages; only successful designs are cached): k_i*, the
// target order, Phi_i and phi_i (sizes and entries, virtual_leader and internal_model) and the
// pole lists of the design block that applies. Not w_i, h_i(0), p0, v0 or the seer flag.
// No tolerance: equal keys mean bit-identical inputs, hence a bit-identical design.
class DesignKey {
 public:
  void add(double x) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &x, sizeof bits);
    add_u64(bits);
  }
  void add_u64(std::uint64_t v) { bytes_.append(reinterpret_cast<const char*>(&v), sizeof v); }
  void add(const Eigen::MatrixXd& M) {
    add_u64(static_cast<std::uint64_t>(M.rows()));
    add_u64(static_cast<std::uint64_t>(M.cols()));
    for (Eigen::Index k = 0; k < M.size(); ++k) add(M.data()[k]);
  }
  void add(const std::vector<std::complex<double>>& poles) {
    add_u64(poles.size());
    for (const auto& p : poles) add(p.real()), add(p.imag());
  }
  void add(const PoleSpec& spec) {
    add_u64(spec.per_axis ? 1 : 0);
    add(spec.flat);
    for (const auto& axis : spec.axes) add(axis);
  }
  std::string take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

std::string design_key(const Scenario& s, std::size_t index) {
  const Drone& drone = s.drones[index];
  const DesignSpec& spec = s.design_for(index);
  DesignKey key;
  key.add(drone.k_nominal);
  key.add_u64(static_cast<std::uint64_t>(static_cast<std::int64_t>(s.target.order)));
  key.add(drone.formation.Phi);
  key.add(drone.formation.phi);
  key.add(spec.controller_poles);
  key.add(spec.observer_poles);
  return key.take();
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
    const Eigen::RowVectorXd k =
        place_axis(drone, pole_path(scenario, index, "controller_poles"), a, "controller", [&] {
          return place_single_input(A_aug, b_aug, d.controller_poles[static_cast<std::size_t>(a)]);
        });
    d.K(a, a) = k(0);
    d.K(a, 3 + a) = k(1);
    d.K.block(a, 6 + a * m, 1, m) = k.tail(m);
    // Observer by duality: eig(a_o^T + c^T k) = eig(a_o + k^T c), so l = -k^T.
    const Eigen::RowVectorXd l = place_axis(drone, pole_path(scenario, index, "observer_poles"), a, "observer", [&] {
      return place_single_input(axis_A(drone.k_nominal).transpose(), kAxisC.transpose(),
                                d.observer_poles[static_cast<std::size_t>(a)]);
    });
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
  // One design per distinct input set (design_key), shared by the drones that have it (its id
  // is the first such drone's). A failing design throws for the first drone
  // (by index) that needs it, exactly as designing every drone would.
  std::unordered_map<std::string, std::size_t> first_with_key;
  for (std::size_t i = 0; i < scenario.drones.size(); ++i) {
    auto [it, inserted] = first_with_key.try_emplace(design_key(scenario, i), i);
    if (inserted) {
      net.drones.push_back(design_drone(scenario, i));
      ++net.distinct_designs;
    } else {
      net.drones.push_shared(it->second);
    }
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
