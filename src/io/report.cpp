#include "formpursuit/io/report.hpp"

#include <cmath>
#include <cstdio>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <unistd.h>

#include "io/lag_report.hpp"
#include "io/switched_report.hpp"

namespace formpursuit {
namespace {

using nlohmann::json;
using Complex = std::complex<double>;

json matrix_json(const Eigen::MatrixXd& M) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    rows.push_back(row);
  }
  return rows;
}

json vector_json(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

json eigen_json(const std::vector<Complex>& eig) {
  json a = json::array();
  for (const auto& l : eig) a.push_back({l.real(), l.imag()});
  return a;
}

// Non-finite numbers have no JSON spelling: they are written as strings "inf"/"-inf"/"nan".
json number_json(double x) { return std::isfinite(x) ? json(x) : json(format_exact(x)); }

std::string list_text(const std::vector<Complex>& v) {
  std::vector<std::string> items;
  for (const Complex& l : v) items.push_back(format_complex(l));
  return elided_list(items);
}

std::string ids_text(const std::vector<int>& ids) {
  std::vector<std::string> items;
  for (int id : ids) items.push_back(std::to_string(id));
  return elided_list(items);
}

std::string polynomial_text(const Eigen::VectorXd& c) {
  const auto m = c.size() - 1;
  std::string s;
  for (Eigen::Index k = 0; k <= m; ++k) {
    const double a = c(k);
    if (a == 0.0) continue;
    const auto power = m - k;
    const std::string mono = power == 0 ? "" : power == 1 ? "l" : "l^" + std::to_string(power);
    const std::string mag = (std::abs(a) == 1.0 && power > 0) ? "" : format_significant(std::abs(a)) + (power ? " " : "");
    s += s.empty() ? (a < 0 ? "-" : "") : (a < 0 ? " - " : " + ");
    s += mag + mono;
  }
  return s;
}

void write_matrix(std::ostream& out, const std::string& title, const Eigen::MatrixXd& M) {
  out << "  " << title << " (" << M.rows() << " x " << M.cols() << "):\n";
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    out << "   ";
    for (Eigen::Index j = 0; j < M.cols(); ++j) out << ' ' << std::setw(11) << format_significant(M(i, j));
    out << '\n';
  }
}

// One aligned check line: label, value, verdict.
void check(std::ostream& out, int& failures, const std::string& label, const std::string& value, bool pass,
           const std::string& note = "") {
  out << "  " << std::left << std::setw(44) << label << std::setw(26) << value << std::right
      << (pass ? "PASS" : "FAIL") << (note.empty() ? "" : "  " + note) << '\n';
  if (!pass) ++failures;
}

void line(std::ostream& out, const std::string& label, const std::string& value) {
  out << "  " << std::left << std::setw(44) << label << value << std::right << '\n';
}

Eigen::MatrixXd per_axis(const Eigen::MatrixXd& M, int order) {
  Eigen::MatrixXd a(order + 1, M.cols() / 3);
  for (int i = 0; i <= order; ++i)
    for (Eigen::Index j = 0; j < a.cols(); ++j) a(i, j) = M(3 * i, 3 * j);
  return a;
}

void write_estimator(std::ostream& out, int& failures, const Scenario& s, const NetworkCertificate& c) {
  const auto& r = c.design.riccati;
  out << "\nTarget estimator (Riccati equation, eq. 5)\n";
  write_matrix(out, "Theta per axis (Theta = theta kron I3)", per_axis(r.Theta, s.target.order));
  write_matrix(out, "F = Theta Pi^T per axis", per_axis(r.F, s.target.order));
  // The verdicts are the certificate's (certify/certification.hpp): one decision for every command.
  check(out, failures, "ARE residual ||.||_F", format_significant(r.residual), riccati_residual_ok(r));
  check(out, failures, "Theta positive definite (min eigenvalue)", format_significant(r.min_eigenvalue),
        theta_positive_definite(r));
}

void write_graph(std::ostream& out, int& failures, const Scenario& s, const NetworkCertificate& c) {
  const auto& g = c.graph;
  std::vector<int> blind, seers;
  for (int i : g.blind) blind.push_back(s.drones[static_cast<std::size_t>(i)].id);
  for (int i : g.seers) seers.push_back(s.drones[static_cast<std::size_t>(i)].id);
  out << "\nCommunication graph\n";
  line(out, "drones / edges", std::to_string(s.drones.size()) + " / " + std::to_string(s.edges.size()));
  line(out, "seers S", ids_text(seers));
  line(out, "blind B", blind.empty() ? "(none)" : ids_text(blind));
  std::string sources;
  for (const auto& comp : g.source_components) {
    sources += sources.empty() ? "source {" : " {";
    sources += ids_text(comp);
    sources += "}";
  }
  check(out, failures, "Assumption 1: spanning tree", sources, g.spanning_tree);
  check(out, failures, "Assumption 2: every blind drone reachable", g.unreachable.empty() ? "yes" : ids_text(g.unreachable),
        g.blind_reachable);
  line(out, "eigenvalues of L1", g.L1_eigenvalues.empty() ? "(no blind drone)" : list_text(g.L1_eigenvalues));
  line(out, "delta(L1)", format_significant(g.delta_L1));
  line(out, "sufficient bound mu_theta > 1/delta(L1)", format_significant(c.mu_theta_bound));
  line(out, "exact threshold mu_theta >", format_significant(c.mu_theta_threshold));
  check(out, failures, "theta-error matrix Hurwitz (abscissa)", format_significant(c.theta_error_abscissa),
        c.theta_error_abscissa < 0.0, "mu_theta = " + format_significant(s.gains.mu_theta));
  check(out, failures, "position consensus (abscissa)", format_significant(c.consensus_abscissa), c.consensus_abscissa < 0.0,
        "mu_eta = " + format_significant(s.gains.mu_eta));
  const auto& b = c.consensus_bias;
  line(out, "consensus bias eta_c*", "(" + format_significant(b.x()) + ", " + format_significant(b.y()) + ", " + format_significant(b.z()) + ")");
}

void write_drone(std::ostream& out, int& failures, const Scenario& s, const NetworkCertificate& c, std::size_t i) {
  const Drone& drone = s.drones[i];
  const DroneDesign& d = c.design.drones[i];
  const DroneCertificate& cert = c.drones[i];
  out << "\nDrone " << drone.id << " (" << (drone.sees_target ? "seer" : "blind") << ", k* = "
      << format_significant(drone.k_nominal) << ", w = " << format_significant(drone.w) << ")\n";
  line(out, "minimal polynomial of Ups_i", polynomial_text(d.imodel.min_poly) + "  (m = " + std::to_string(d.imodel.m) + ")");
  const char* axis = "xyz";
  for (int a = 0; a < 3; ++a)
    line(out, std::string("controller / observer poles, ") + axis[a],
         list_text(d.controller_poles[static_cast<std::size_t>(a)]) + " / " +
             list_text(d.observer_poles[static_cast<std::size_t>(a)]));
  write_matrix(out, "K = [K1, K2]", d.K);
  write_matrix(out, "L", d.L);
  check(out, failures, "Abar_ci(0) eigenvalues = requested poles", format_significant(cert.placement_error),
        placement_ok(cert), "(max relative error)");
  check(out, failures, "Abar_ci(0) Hurwitz (abscissa)", format_significant(cert.abscissa_nominal), cert.abscissa_nominal < 0.0);
  if (cert.tau > 0.0)  // with an inner-loop lag the local loop is Abar_ci(w_i, tau_i) (model.md section 12)
    check(out, failures, "Abar_ci(w_i, tau_i) Hurwitz (abscissa)", format_significant(cert.abscissa), cert.robust(),
          cert.robust() ? "w_i in W_i(tau_i)" : "w_i outside W_i(tau_i): the loop diverges");
  else
    check(out, failures, "Abar_ci(w_i) Hurwitz (abscissa)", format_significant(cert.abscissa), cert.robust(),
          cert.robust() ? "w_i in W_i" : "w_i outside the robustness set W_i: the loop diverges");
  const auto& reg = cert.regulator;
  check(out, failures, "regulator equations residual", format_significant(reg.residual),
        regulator_residual_ok(cert, d));
  check(out, failures, "output residual ||C_i X_i - Pi_i||_F", format_significant(reg.output_residual),
        output_residual_ok(cert));
}

/// --sample-period: the sampled loop's spectral radius at T and the largest stable T.
json sampled_json(const SampledAnalysis& a) {
  const SampledStability& st = a.stability;
  return {{"sample_period", st.T},          {"spectral_radius", st.spectral_radius},
          {"spectral_radius_exact", st.exact},
          {"stable", st.stable()},          {"consensus_radius", st.consensus_radius},
          {"theta_radius", st.theta_radius}, {"drone_radius", st.drone_radius},
          {"largest_stable_period", a.largest_stable_period}};
}

/// links.delay_samples: rho(T, d) and the delay margin d_max(T) (loop/unreliable_links.hpp).
json delay_json(const SampledAnalysis& a) {
  const DelayMargin& m = *a.delay;
  json d_max = m.unbounded() ? json("unbounded") : m.d_max ? json(*m.d_max) : json(nullptr);
  return {{"delay_samples", m.delay_samples},
          {"radius", m.radius},
          {"radius_undelayed", m.radius_undelayed},
          {"stable", m.radius < 1.0},
          {"acyclic", m.acyclic},
          {"d_max", d_max},
          {"search_limit", m.search_limit},
          {"search_exhausted", m.search_exhausted},
          {"loss_ignored", a.delay_loss_ignored}};
}

void write_delay_text(std::ostream& out, const SampledAnalysis& a) {
  const DelayMargin& m = *a.delay;
  out << "  delayed loop (links.delay_samples d = " << m.delay_samples << "): rho(T, d) " << format_significant(m.radius, 10)
      << (m.radius < 1.0 ? " stable" : " unstable")
      << (a.delay_loss_ignored ? " (lossless; with links.loss > 0 the loop is time-varying: no exact radius)" : "") << "\n";
  out << "  delay margin d_max(T): ";
  if (m.unbounded())
    out << "unbounded (the graph is acyclic: delayed messages only feed downstream, rho(T, d) = rho(T, 0) for every d)";
  else if (m.d_max && *m.d_max < 0)
    out << "none (rho(T, 0) >= 1)";
  else if (m.d_max)
    out << *m.d_max << " samples (" << format_significant(static_cast<double>(*m.d_max) * m.T) << " s; rho(T, d_max + 1) >= 1)";
  else
    out << "at least " << m.search_limit << " samples (search limit: the lifted loop's dense size)";
  out << "\n";
}

void write_sampled_text(std::ostream& out, const SampledAnalysis& a) {
  const SampledStability& st = a.stability;
  out << "\nSampled-data law (model.md section 9), T = " << format_significant(st.T) << " s\n";
  out << "  spectral radius (exosystem and consensus-zero modes excluded): " << format_significant(st.spectral_radius, 10)
      << (st.stable() ? " stable" : " unstable")
      << (st.exact ? "" : " (the largest block radius: the loop is beyond the dense limit of " +
                              std::to_string(kExactSampledStates) + " states, so the coupling of the consensus errors with the drones is left out)")
      << "\n";
  std::vector<std::string> drones;
  for (double r : st.drone_radius) drones.push_back(format_significant(r, 10));
  out << "  block radii: consensus " << format_significant(st.consensus_radius, 10) << ", theta error "
      << format_significant(st.theta_radius, 10) << ", drones " << elided_list(drones);
  out << "\n  largest stable sample period: " << format_significant(a.largest_stable_period) << " s\n";
}

/// The feedforward baseline's predicted steady error (model.md section 8), per drone.
json baseline_json(const FeedforwardBaseline& b) {
  json drones = json::array();
  for (const auto& e : b.drones)
    drones.push_back({{"id", e.id}, {"steady_error_amplitude", e.amplitude}, {"E", matrix_json(e.E)},
                      {"regulator_residual", e.residual}});
  return {{"abscissa", b.abscissa}, {"drones", drones}};
}

void write_baseline_text(std::ostream& out, const FeedforwardBaseline& b, double t_end) {
  out << "\nFeedforward baseline (model.md section 8, --controller feedforward)\n";
  out << "  abscissa (non-exosystem modes): " << format_significant(b.abscissa)
      << (b.abscissa < 0 ? " stable" : " unstable") << "\n";
  for (const auto& e : b.drones)
    out << "  drone " << e.id << ": predicted steady error (C X - Pi_i) varpi_i(t), amplitude over [0, "
        << format_significant(t_end) << "] s: " << format_significant(e.amplitude) << " m (regulator residual "
        << format_significant(e.residual, 3) << ")\n";
}

}  // namespace

json report_json(const Scenario& s, const NetworkCertificate& c) {
  const auto& g = c.graph;
  json j;
  j["scenario"] = s.name;
  j["target_order"] = s.target.order;
  j["Theta"] = matrix_json(c.design.riccati.Theta);
  j["F"] = matrix_json(c.design.riccati.F);
  j["are_residual"] = c.design.riccati.residual;
  j["assumptions"] = {{"spanning_tree", g.spanning_tree},
                      {"blind_reachable", g.blind_reachable},
                      {"source_components", g.source_components},
                      {"unreachable", g.unreachable}};
  json lap = json::array();
  for (int col = 0; col < g.L.outerSize(); ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(g.L, col); it; ++it)
      if (it.value() != 0.0)
        lap.push_back({s.drones[static_cast<std::size_t>(it.row())].id, s.drones[static_cast<std::size_t>(col)].id, it.value()});
  j["laplacian"] = lap;
  j["L1_eigenvalues"] = eigen_json(g.L1_eigenvalues);
  j["delta_L1"] = number_json(g.delta_L1);
  j["mu_theta_bound"] = number_json(c.mu_theta_bound);
  j["mu_theta_threshold"] = number_json(c.mu_theta_threshold);
  j["mu_eta"] = s.gains.mu_eta;
  j["mu_theta"] = s.gains.mu_theta;
  j["theta_error_abscissa"] = number_json(c.theta_error_abscissa);
  j["consensus_abscissa"] = number_json(c.consensus_abscissa);
  j["network_abscissa"] = number_json(c.network_abscissa);
  j["consensus_bias"] = vector_json(c.consensus_bias);
  j["all_robust"] = c.all_robust();
  j["certified"] = c.certified();
  j["nominal_failures"] = c.nominal_failures();
  j["warnings"] = c.warnings;
  json drones = json::array();
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    const auto& d = c.design.drones[i];
    const auto& cert = c.drones[i];
    drones.push_back({{"id", s.drones[i].id},
                      {"sees_target", s.drones[i].sees_target},
                      {"k_nominal", s.drones[i].k_nominal},
                      {"w", s.drones[i].w},
                      {"min_poly", vector_json(d.imodel.min_poly)},
                      {"K", matrix_json(d.K)},
                      {"L", matrix_json(d.L)},
                      {"G1", matrix_json(d.imodel.G1)},
                      {"G2", matrix_json(d.imodel.G2)},
                      {"eigenvalues_nominal", eigen_json(cert.eigenvalues_nominal)},
                      {"eigenvalues", eigen_json(cert.eigenvalues)},
                      {"abscissa_nominal", cert.abscissa_nominal},
                      {"abscissa", cert.abscissa},
                      {"robust", cert.robust()},
                      {"placement_error", cert.placement_error},
                      {"regulator_solvable", cert.regulator.solvable},
                      {"regulator_residual", number_json(cert.regulator.residual)},
                      {"output_residual", number_json(cert.regulator.output_residual)}});
  }
  j["drones"] = drones;
  return j;
}

void write_report_text(std::ostream& out, const Scenario& s, const NetworkCertificate& c) {
  int failures = 0;
  out << "formpursuit analyze: scenario \"" << escape_control(s.name) << "\", " << s.drones.size() << " drones ("
      << c.graph.seers.size() << (c.graph.seers.size() == 1 ? " seer, " : " seers, ") << c.graph.blind.size()
      << " blind), target order " << s.target.order << '\n';
  write_estimator(out, failures, s, c);
  write_graph(out, failures, s, c);
  for (std::size_t i = 0; i < s.drones.size(); ++i) write_drone(out, failures, s, c, i);
  out << "\nNetwork\n";
  check(out, failures, "network abscissa", format_significant(c.network_abscissa), c.network_abscissa < 0.0,
        c.network_abscissa < 0.0 ? "every tracking error converges" : "unstable");
  for (const auto& w : c.warnings) out << "warning: " << w << '\n';
  out << "\n" << (failures == 0 ? "All checks PASS" : std::to_string(failures) + " check(s) FAIL") << '\n';
}

json report_json(const Scenario& s, const Analysis& a) {
  json j = report_json(s, a.certificate);
  j["feedforward_baseline"] = baseline_json(a.baseline);
  if (a.sampled) j["sampled"] = sampled_json(*a.sampled);
  if (a.sampled && a.sampled->delay) j["delay_margin"] = delay_json(*a.sampled);
  if (a.switched) add_switched_json(j, s, *a.switched);
  if (!a.lag.empty()) add_lag_json(j, s, a.lag);
  return j;
}

void write_report_text(std::ostream& out, const Scenario& s, const Analysis& a) {
  write_report_text(out, s, a.certificate);
  write_baseline_text(out, a.baseline, s.simulation.t_end);
  if (a.sampled) write_sampled_text(out, *a.sampled);
  if (a.sampled && a.sampled->delay) write_delay_text(out, *a.sampled);
  if (a.switched) write_switched_text(out, s, *a.switched);
  if (!a.lag.empty()) write_lag_text(out, s, a.lag);
}

}  // namespace formpursuit
