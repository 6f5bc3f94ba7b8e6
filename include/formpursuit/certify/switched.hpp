#pragma once
/// @file
/// The certificate of a switching topology (model.md section 10): the Assumption 1-2 checks
/// per graph and for the union over one period, and for a periodic schedule with intervals
/// (g_1, D_1), ..., (g_r, D_r) (sum D_k = P) the exact monodromy matrices, per axis,
///     M_eta   = expm(-mu_eta L_{g_r} D_r) ... expm(-mu_eta L_{g_1} D_1)                (N x N)
///     M_theta = expm(E_{g_r} D_r) ... expm(E_{g_1} D_1),  E_g = I kron J_{n+1} - mu_theta L1_g kron f pi
/// (|B|(n+1) square; f = theta pi^T, theta the per-axis Riccati solution, pi = [1, 0..0]).
/// M_eta is row-stochastic: rho_eta is the largest |lambda| other than its eigenvalue 1
/// (1 itself when that eigenvalue is not simple); rho_theta is the spectral radius of
/// M_theta. The switched consensus bias is eta_c* = (nu_M^T kron I3) eta_bar(0), nu_M the left
/// eigenvector of M_eta for 1 with sum 1. The swarm converges iff rho_eta < 1, rho_theta < 1
/// and every Abar_ci(w_i) is Hurwitz.

#include <Eigen/Dense>
#include <optional>
#include <string>
#include <vector>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/model/switching.hpp"

namespace formpursuit {

/// Assumptions 1-2 of one graph (or of a union of graphs).
struct GraphAssumptions {
  std::string name;                                 ///< the graph's name, or "union"
  bool spanning_tree{false};                        ///< Assumption 1
  std::vector<std::vector<int>> source_components;  ///< ids, one list per source SCC
  bool blind_reachable{false};                      ///< Assumption 2
  std::vector<int> unreachable;                     ///< ids of the blind drones no seer reaches
};

/// The exact certificate of a periodic schedule.
struct PeriodicCertificate {
  double period{0.0};                 ///< P, s
  std::vector<PeriodInterval> intervals;
  double rho_eta{0.0};                ///< largest |lambda| of M_eta other than the simple 1
  double rho_theta{0.0};              ///< spectral radius of M_theta (0 without blind drones)
  double rate_eta{0.0};               ///< ln(rho_eta) / P, 1/s (-inf for rho = 0)
  double rate_theta{0.0};             ///< ln(rho_theta) / P, 1/s
  bool eigenvalue_one_simple{false};  ///< the union has a spanning tree (then 1 is simple)
  Eigen::VectorXd nu;                 ///< nu_M, indexed like Scenario::drones (empty unless simple)
  Eigen::Vector3d consensus_bias{Eigen::Vector3d::Zero()};  ///< the switched eta_c*
  bool drones_hurwitz{false};         ///< every Abar_ci(w_i) Hurwitz
  /// rho_eta < 1, rho_theta < 1 and every Abar_ci(w_i) Hurwitz.
  bool converges() const { return rho_eta < 1.0 && rho_theta < 1.0 && drones_hurwitz; }
};

struct SwitchedCertificate {
  std::string signal;                   ///< Switching::describe()
  std::vector<GraphAssumptions> graphs;  ///< per graph, in the file's order
  /// The union of the graphs over one period (periodic), of the schedule's graphs (finite
  /// schedule) or of all graphs (random dwell).
  GraphAssumptions joint;
  std::optional<PeriodicCertificate> periodic;  ///< periodic schedules only
  bool random{false};                   ///< random dwell: no closed-form certificate
  /// The predicted eta_c*: periodic, the periodic certificate's; a finite schedule, nu_last^T
  /// M eta_bar(0) with M the product of expm(-mu_eta L_g D) over the schedule's intervals
  /// before the last and nu_last the last graph's consensus weights; none for random dwell or
  /// when the eigenvalue 1 is not simple (no spanning tree in the union / the last graph).
  std::optional<Eigen::Vector3d> consensus_bias;
};

/// Assumptions 1-2 of `scenario` (a scenario on one fixed graph), named `name`.
GraphAssumptions graph_assumptions(const Scenario& scenario, const std::string& name);

/// The per-axis monodromy M_eta over one period of a periodic schedule (N x N, dense).
/// @throws std::invalid_argument unless the scenario has a periodic switching schedule.
Eigen::MatrixXd eta_monodromy(const Scenario& scenario);

/// The per-axis monodromy M_theta over one period (|B|(n+1) square, blind drones ascending).
/// @param riccati  the design's Riccati solution (Theta = theta kron I3).
/// @throws std::invalid_argument unless the scenario has a periodic switching schedule.
Eigen::MatrixXd theta_monodromy(const Scenario& scenario, const RiccatiSolution& riccati);

/// The whole switched certificate; `drones` are the per-drone certificates (graph-free).
/// Dense in N and |B|(n+1): meant for swarms of up to a few thousand drones.
/// @throws std::invalid_argument unless the scenario has a switching block.
/// @throws NumericalError if an eigenvalue iteration fails.
SwitchedCertificate certify_switching(const Scenario& scenario, const RiccatiSolution& riccati,
                                      const std::vector<DroneCertificate>& drones);

}  // namespace formpursuit
