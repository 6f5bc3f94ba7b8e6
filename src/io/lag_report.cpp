#include "io/lag_report.hpp"

#include "formpursuit/core/format.hpp"

namespace formpursuit {

using nlohmann::json;

void add_lag_json(json& j, const Scenario& scenario, const std::vector<DroneLag>& lag) {
  json drones = json::array();
  for (std::size_t i = 0; i < lag.size(); ++i) {
    const DroneLag& l = lag[i];
    json set = json::array();
    for (const auto& iv : l.set.intervals)
      set.push_back({{"w_lo", iv.lo}, {"w_hi", iv.hi}, {"margin", iv.margin}, {"w_at_margin", iv.w_at_margin}});
    drones.push_back({{"id", l.id},
                      {"tau", l.tau},
                      {"tau_max", l.margin.unbounded() ? json("unbounded") : json(l.margin.tau_max)},
                      {"w", scenario.drones[i].w},
                      {"w_in_W_tau", l.set.contains(scenario.drones[i].w)},
                      {"W_tau", set}});
  }
  j["lag"] = {{"drones", drones}};
}

void write_lag_text(std::ostream& out, const Scenario& scenario, const std::vector<DroneLag>& lag) {
  out << "\nInner-loop lag (model.md section 12): tau a_i' = u_i - a_i, Abar_ci(w, tau)\n";
  for (std::size_t i = 0; i < lag.size(); ++i) {
    const DroneLag& l = lag[i];
    const double w = scenario.drones[i].w;
    out << "  drone " << l.id << ": tau " << format_significant(l.tau) << " s, tau_max ";
    if (l.margin.unbounded())
      out << "unbounded (Abar_ci(w_i, tau) is Hurwitz for every tau > 0)";
    else if (l.margin.tau_max == 0.0)
      out << "0 (Abar_ci(w_i) is not Hurwitz)";
    else
      out << format_significant(l.margin.tau_max, 10) << " s (Abar_ci(w_i, tau) Hurwitz for 0 < tau < tau_max)";
    out << (l.margin.unbounded() || l.tau < l.margin.tau_max ? "" : "; tau >= tau_max: the loop diverges") << "\n";
    out << "    W_i(tau) in [" << format_significant(l.set.w_min) << ", " << format_significant(l.set.w_max) << "]: ";
    if (l.set.intervals.empty()) out << "empty";
    for (std::size_t k = 0; k < l.set.intervals.size(); ++k) {
      const auto& iv = l.set.intervals[k];
      out << (k ? ", " : "") << "[" << format_significant(iv.lo, 10) << (iv.lo_at_edge ? " (search edge)" : "") << ", "
          << format_significant(iv.hi, 10) << (iv.hi_at_edge ? " (search edge)" : "") << "]";
    }
    out << "; w_i = " << format_significant(w) << (l.set.contains(w) ? " inside" : " outside") << "\n";
  }
}

}  // namespace formpursuit
