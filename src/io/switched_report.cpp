#include "io/switched_report.hpp"

#include <cmath>
#include <string>

#include "formpursuit/core/format.hpp"
#include "formpursuit/model/switching.hpp"

namespace formpursuit {
namespace {

using nlohmann::json;

json number(double x) { return std::isfinite(x) ? json(x) : json(format_exact(x)); }

json assumptions_json(const GraphAssumptions& a) {
  return {{"name", a.name},
          {"spanning_tree", a.spanning_tree},
          {"blind_reachable", a.blind_reachable},
          {"source_components", a.source_components},
          {"unreachable", a.unreachable}};
}

std::string ids(const std::vector<int>& v) {
  std::vector<std::string> items;
  for (int id : v) items.push_back(std::to_string(id));
  return elided_list(items);
}

std::string components(const std::vector<std::vector<int>>& c) {
  std::vector<std::string> items;
  for (const auto& comp : c) items.push_back("{" + ids(comp) + "}");
  return elided_list(items);
}

void write_assumptions(std::ostream& out, const std::string& label, const GraphAssumptions& a) {
  out << "  " << label << ": Assumption 1 (spanning tree) " << (a.spanning_tree ? "holds" : "fails");
  if (!a.spanning_tree) out << " (source components " << components(a.source_components) << ")";
  out << "; Assumption 2 (every blind drone reachable) " << (a.blind_reachable ? "holds" : "fails");
  if (!a.blind_reachable) out << " (never reached: drones " << ids(a.unreachable) << ")";
  out << "\n";
}

std::string vec3(const Eigen::Vector3d& v) {
  return "(" + format_significant(v.x(), 10) + ", " + format_significant(v.y(), 10) + ", " +
         format_significant(v.z(), 10) + ")";
}

}  // namespace

void add_switched_json(json& j, const Scenario& scenario, const SwitchedCertificate& c) {
  json graphs = json::array();
  for (const auto& g : c.graphs) graphs.push_back(assumptions_json(g));
  json sw = {{"signal", c.signal}, {"graphs", graphs}, {"union", assumptions_json(c.joint)}, {"random", c.random}};
  json reference = json::array();
  for (const Edge& e : reference_edges(scenario)) reference.push_back({{"from", e.from}, {"to", e.to}, {"weight", e.weight}});
  sw["reference_edges"] = reference;
  if (c.consensus_bias) sw["consensus_bias"] = {c.consensus_bias->x(), c.consensus_bias->y(), c.consensus_bias->z()};
  j["switching"] = sw;
  if (!c.periodic) return;
  const PeriodicCertificate& p = *c.periodic;
  j["rho_eta"] = number(p.rho_eta);
  j["rho_theta"] = number(p.rho_theta);
  j["rate_eta"] = number(p.rate_eta);
  j["rate_theta"] = number(p.rate_theta);
  j["switched_consensus_bias"] =
      p.eigenvalue_one_simple ? json{p.consensus_bias.x(), p.consensus_bias.y(), p.consensus_bias.z()} : json(nullptr);
  j["switched_converges"] = p.converges();
}

void write_switched_text(std::ostream& out, const Scenario& scenario, const SwitchedCertificate& c) {
  (void)scenario;
  out << "\nSwitching topologies (model.md section 10): " << c.signal << "\n";
  out << "  the sections above use the reference graph: the signal's time average (periodic), its last graph\n"
         "  (finite schedule) or the mean of the graphs (random dwell)\n";
  for (const auto& g : c.graphs) write_assumptions(out, "graph \"" + escape_control(g.name) + "\"", g);
  write_assumptions(out, c.random ? "union of all graphs" : "union over one period", c.joint);
  if (c.random) {
    out << "  random dwell: no closed-form certificate; simulate the realised schedule (simulate) or estimate\n"
           "  P(converged) over schedule seeds\n";
    return;
  }
  if (!c.periodic) {
    out << "  finite schedule: the last graph holds for ever, so the sections above decide convergence\n";
    if (c.consensus_bias) out << "  consensus bias eta_c* after the schedule: " << vec3(*c.consensus_bias) << " m\n";
    return;
  }
  const PeriodicCertificate& p = *c.periodic;
  out << "  period " << format_significant(p.period) << " s, intervals";
  for (const auto& iv : p.intervals)
    out << " " << escape_control(c.graphs[iv.graph].name) << " " << format_significant(iv.duration) << " s";
  out << "\n";
  out << "  rho_eta (M_eta, eigenvalue 1 excluded): " << format_significant(p.rho_eta, 10) << ", rate "
      << format_significant(p.rate_eta, 10) << " 1/s" << (p.rho_eta < 1.0 ? " PASS" : " FAIL") << "\n";
  out << "  rho_theta (M_theta spectral radius): " << format_significant(p.rho_theta, 10) << ", rate "
      << format_significant(p.rate_theta, 10) << " 1/s" << (p.rho_theta < 1.0 ? " PASS" : " FAIL") << "\n";
  out << "  every Abar_ci(w_i) Hurwitz: " << (p.drones_hurwitz ? "yes PASS" : "no FAIL") << "\n";
  if (p.eigenvalue_one_simple) out << "  switched consensus bias eta_c* = nu_M^T eta_bar(0): " << vec3(p.consensus_bias) << " m\n";
  else out << "  switched consensus bias: none (the eigenvalue 1 of M_eta is not simple)\n";
  out << "  verdict: " << (p.converges() ? "the switched swarm converges" : "the switched swarm does not converge") << "\n";
}

}  // namespace formpursuit
