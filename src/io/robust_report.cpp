#include "formpursuit/io/robust_report.hpp"

#include <sstream>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/core/limits.hpp"
#include "formpursuit/model/lag.hpp"
#include "formpursuit/model/ranges.hpp"

namespace formpursuit {
namespace {

std::string endpoint_text(double w, bool at_edge) {
  return format_significant(w, 12) + (at_edge ? " (search edge)" : "");
}

void print_drone(std::ostream& out, const Drone& drone, const AbscissaEvaluator& ev, const RobustnessSet& set) {
  out << "drone " << drone.id << " (" << (drone.sees_target ? "seer" : "blind") << ", k* = " << format_significant(drone.k_nominal)
      << "): " << set.cuts.size() << " imaginary-axis crossings in range, " << set.intervals.size()
      << (set.intervals.size() == 1 ? " interval\n" : " intervals\n");
  for (const auto& iv : set.intervals) {
    std::string range = "[" + endpoint_text(iv.lo, iv.lo_at_edge) + ", " + endpoint_text(iv.hi, iv.hi_at_edge) + "]";
    if (range.size() < 56) range.resize(56, ' ');
    out << "  W_i  " << range << "  margin " << format_padded(iv.margin, -10) << " at w = " << format_significant(iv.w_at_margin)
        << '\n';
  }
  if (set.intervals.empty()) out << "  W_i is empty in the search range\n";
  const double a = ev.abscissa(drone.w);
  const bool in_range = set.w_min <= drone.w && drone.w <= set.w_max;
  out << "  scenario w_i = " << format_significant(drone.w)
      << (set.contains(drone.w) ? " lies INSIDE W_i" : in_range ? " lies OUTSIDE W_i" : " lies outside the search range")
      << " (abscissa of Abar_ci(w_i) = " << format_significant(a) << ")\n\n";
}

}  // namespace

void write_robust_text(std::ostream& out, const Scenario& scenario, const RobustAnalysis& analysis) {
  out << "formpursuit robust: scenario \"" << escape_control(scenario.name) << "\", " << scenario.drones.size()
      << " drones, w searched in [" << format_significant(analysis.options.w_min) << ", "
      << format_significant(analysis.options.w_max) << "]\n"
      << "W_i = { w : Abar_ci(w) Hurwitz } with true damping k_i = k_i* + w; margin = max of -abscissa on "
         "the interval\n";
  if (any_lag(scenario))  // the evaluators are of Abar_ci(w, tau_i) (certify/robustness.hpp)
    out << "with the inner-loop lag tau_i (model.md section 12): W_i = W_i(tau_i) = { w : Abar_ci(w, tau_i) Hurwitz }\n";
  out << "\n";
  for (std::size_t i = 0; i < analysis.sets.size(); ++i)
    print_drone(out, scenario.drones[i], analysis.model.drones[i], analysis.sets[i]);
}

std::string robust_intervals_csv(const Scenario& scenario, const RobustAnalysis& analysis) {
  std::ostringstream csv;
  csv << "drone,w_lo,w_hi,margin,w_at_margin\n";
  for (std::size_t i = 0; i < analysis.sets.size(); ++i)
    for (const auto& iv : analysis.sets[i].intervals)
      csv << scenario.drones[i].id << ',' << format_exact(iv.lo) << ',' << format_exact(iv.hi) << ','
          << format_exact(iv.margin) << ',' << format_exact(iv.w_at_margin) << '\n';
  return csv.str();
}

void check_curve_points(long long points) {
  if (const auto why = count_text_violation(ranges::curve_points, std::to_string(points)))
    throw UsageError("--curve-points: " + *why);  // the command line's words (model/ranges.hpp)
}

std::string abscissa_curve_csv(const Scenario& scenario, const RobustAnalysis& analysis, long long points) {
  return abscissa_curve_csv(scenario, analysis, points, {});
}

std::string abscissa_curve_csv(const Scenario& scenario, const RobustAnalysis& analysis, long long points,
                               const std::function<void(double, double)>& progress) {
  check_curve_points(points);
  const double lo = analysis.options.w_min, hi = analysis.options.w_max;
  std::string csv = "w";
  for (const auto& d : scenario.drones) csv += ",abscissa_" + std::to_string(d.id);
  csv += '\n';
  for (long long k = 0; k < points; ++k) {
    const double w = k + 1 == points ? hi : lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(points - 1);
    append_exact(csv, w);
    for (const auto& ev : analysis.model.drones) {
      csv += ',';
      append_exact(csv, ev.abscissa(w));
    }
    csv += '\n';
    if (progress) progress(static_cast<double>(k + 1), static_cast<double>(points));
  }
  return csv;
}

}  // namespace formpursuit
