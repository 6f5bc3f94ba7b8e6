#pragma once
/// @file
/// Scenario: the swarm, target, graph, gains and design choices of one run,
/// parsed from JSON (with comments) and validated field by field.

#include <Eigen/Dense>
#include <array>
#include <complex>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "formpursuit/core/enum_names.hpp"
#include "formpursuit/core/limits.hpp"
#include "formpursuit/model/unreliable.hpp"

namespace formpursuit {

/// A list of poles, either flat (dealt to the axes by model.md section 5) or
/// given explicitly per axis (x, y, z).
struct PoleSpec {
  bool per_axis{false};
  std::vector<std::complex<double>> flat;                ///< used when !per_axis
  std::array<std::vector<std::complex<double>>, 3> axes;  ///< used when per_axis
  /// Total number of poles.
  std::size_t size() const {
    return per_axis ? axes[0].size() + axes[1].size() + axes[2].size() : flat.size();
  }
};

/// Poles of K_i (controller, 3(2+m) of them) and L_i (observer, 6).
struct DesignSpec {
  PoleSpec controller_poles;
  PoleSpec observer_poles;
};

/// Local formation generator h' = Phi h, r_f = phi h (model.md section 4).
/// Empty (0 x 0, 3 x 0, 0) for a drone without formation.
struct Formation {
  Eigen::MatrixXd Phi;  ///< n_i x n_i
  Eigen::MatrixXd phi;  ///< 3 x n_i
  Eigen::VectorXd h0;   ///< n_i
  int order() const { return static_cast<int>(h0.size()); }
};

struct Drone {
  int id{0};               ///< positive, unique
  int file_index{0};       ///< position in the file's "drones" array (for messages)
  double k_nominal{0.0};   ///< k_i*
  double w{0.0};           ///< uncertainty w_i: true damping k_i = k_i* + w_i
  bool sees_target{false}; ///< seer (measures p_i - r0) or blind
  Eigen::Vector3d p0{Eigen::Vector3d::Zero()};
  Eigen::Vector3d v0{Eigen::Vector3d::Zero()};
  Formation formation;
  std::optional<DesignSpec> design;  ///< overrides Scenario::design when present
  /// Actuator limit of this drone, m/s^2 per axis (model.md section 12); overrides
  /// Scenario::limits.u_max. +inf: no limit.
  std::optional<double> u_max;
  /// Inner-loop lag of this drone, s (model.md section 12); overrides Scenario::inner_loop.tau.
  std::optional<double> tau;
  /// `drones[k] (id i)`, the JSON path prefix used in error messages.
  std::string json_path() const;
};

/// Directed edge: drone `to` receives from drone `from`, a_{to,from} = weight.
struct Edge {
  int from{0};
  int to{0};
  double weight{1.0};
};

/// Polynomial target r0(t) of known order n; state0 = v0(0) = col(r0, r0', ..., r0^(n))
/// at t = 0 (derivative-major, 3 entries per derivative).
struct Target {
  int order{0};
  Eigen::VectorXd state0;
};

struct Gains {
  double mu_eta{0.0};
  double mu_theta{0.0};
};

/// Initial value of one estimator/controller state: a scalar filling every entry,
/// or one vector per drone (indexed like Scenario::drones, i.e. by ascending id).
struct InitialValues {
  double fill{0.0};
  std::vector<Eigen::VectorXd> per_drone;  ///< empty means "use fill"
  std::vector<std::string> entry_paths;    ///< JSON path of each per_drone entry, for messages
  /// The initial vector of drone `index` with `size` entries.
  /// @throws ScenarioError naming the entry's JSON path if a per-drone vector has another size.
  Eigen::VectorXd value(std::size_t index, Eigen::Index size) const;
};

/// How the internal-model controller reacts to a clipped input (model.md section 12;
/// docs/flight-loop.md section 2): none (z_i runs on as in section 5) or the observer form
/// z_i' = Gc_i z_i + Gin_i ehat_i + Lambda_i (sat(u_i) - u_i), Lambda_i placing
/// eig(Gc_ia - Lambda_ia K_ia) at each axis's controller poles (loop/saturation.hpp).
enum class AntiWindup { none, observer };

inline constexpr std::array<EnumName<AntiWindup>, 2> kAntiWindupNames{
    {{AntiWindup::none, "none"}, {AntiWindup::observer, "observer"}}};
constexpr const auto& enum_table(AntiWindup) { return kAntiWindupNames; }

/// The scenario's `limits` block: actuator limits (model.md section 12).
struct ActuatorLimits {
  double u_max{__builtin_huge_val()};  ///< m/s^2 per axis, every drone without its own; +inf: none
  AntiWindup anti_windup{AntiWindup::none};
};

/// The scenario's `inner_loop` block: the lag tau a' = sat(u) - a (model.md section 12).
struct InnerLoop {
  double tau{0.0};  ///< s, every drone without its own; 0: no lag
};

struct SimulationSettings {
  double t_end{60.0};
  double dt{0.05};
  double rtol{1e-10};
  double atol{1e-10};
  /// `simulation.sample_period`: the sampled-data law's T (s); `--sample-period` overrides it.
  std::optional<double> sample_period;
};

struct Switching;  // model/switching.hpp

struct Scenario {
  std::string name;
  Target target;
  std::vector<Drone> drones;  ///< sorted by ascending id
  std::vector<Edge> edges;
  Gains gains;
  DesignSpec design;
  InitialValues eta;    ///< eta_i(0), 3 entries per drone
  InitialValues theta;  ///< theta_i(0), 3(n+1) entries per drone
  InitialValues z;      ///< z_i(0), 6 + 3 m_i entries per drone
  SimulationSettings simulation;
  ActuatorLimits limits;  ///< `limits` (absent: no limit)
  InnerLoop inner_loop;   ///< `inner_loop` (absent: no lag)
  std::optional<LinkSettings> links;   ///< `links` (sampled law only; model/unreliable.hpp)
  std::optional<NoiseSettings> noise;  ///< `noise` (sampled law only)
  /// The optional `switching` block (model.md section 10, model/switching.hpp); null for a
  /// fixed topology. Immutable and shared by copies. With it, `edges` may be empty (omitted in
  /// the file): Switching::static_graph says whether the file gave a static graph.
  std::shared_ptr<const Switching> switching;

  /// Index into `drones` of the drone with this id, or -1.
  int index_of(int id) const;
  /// The design block that applies to drone `index` (its own or the global one).
  const DesignSpec& design_for(std::size_t index) const;
  /// 3(n+1): the target state dimension.
  int target_dim() const { return 3 * (target.order + 1); }
};

/// Parses and validates scenario JSON text (comments allowed).
/// @param source  the file name, used as the prefix of error messages.
/// @throws ScenarioError naming the JSON path of the first invalid value.
Scenario parse_scenario(std::string_view text, const std::string& source = "scenario");

/// Reads and parses a scenario file.
/// @throws ScenarioError if the file is unreadable, empty or invalid.
Scenario load_scenario(const std::string& path);

/// The paper's Section-4 scenario, identical to data/scenarios/paper-sec4.json.
std::string_view embedded_paper_scenario();

/// parse_scenario(embedded_paper_scenario()).
Scenario paper_scenario();

}  // namespace formpursuit
