#include "formpursuit/model/switching.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/core/limits.hpp"
#include "formpursuit/core/rng.hpp"

namespace formpursuit {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

[[noreturn]] void too_many(double count) {
  throw UsageError("the switching signal has " + format_significant(count) + " intervals up to t_end; at most " +
                   std::to_string(kMaxSwitchingIntervals) + " are supported (shorten --t-end or lengthen the dwell/period)");
}

void push_merged(std::vector<SwitchingSegment>& out, double start, double end, std::size_t g) {
  if (!out.empty() && out.back().graph == g) {
    out.back().end = end;
    return;
  }
  out.push_back({start, end, g});
}

}  // namespace

std::size_t random_graph_index(std::uint64_t seed, std::uint64_t k, std::size_t graphs) {
  const double u = counter_uniform(seed, k, 0, 0);
  const auto g = static_cast<std::size_t>(std::floor(u * static_cast<double>(graphs)));
  return std::min(g, graphs - 1);
}

std::size_t Switching::graph_at(double t) const {
  if (random) {
    const double k = std::floor(t / random->dwell);
    return random_graph_index(random->seed, static_cast<std::uint64_t>(std::max(0.0, k)), graphs.size());
  }
  double local = t;
  if (period) {
    const double c = std::floor(t / *period);
    local = t - c * *period;
    // t just below a multiple of P may leave local = P after rounding: that is the next cycle.
    if (local >= *period) local = 0.0;
  }
  std::size_t k = 0;
  while (k + 1 < schedule.size() && schedule[k + 1].t <= local) ++k;
  return schedule[k].graph;
}

std::vector<SwitchingSegment> Switching::segments(double t_end) const {
  std::vector<SwitchingSegment> out;
  if (random) {
    const double tau = random->dwell;
    const double count = std::floor(t_end / tau) + 1.0;
    if (count > static_cast<double>(kMaxSwitchingIntervals)) too_many(count);
    const auto n = static_cast<std::uint64_t>(count);
    for (std::uint64_t k = 0; k < n; ++k)
      push_merged(out, static_cast<double>(k) * tau, static_cast<double>(k + 1) * tau,
                  random_graph_index(random->seed, k, graphs.size()));
    return out;
  }
  if (!period) {
    for (std::size_t k = 0; k < schedule.size(); ++k) {
      if (schedule[k].t > t_end && !out.empty()) break;
      const double end = k + 1 < schedule.size() ? schedule[k + 1].t : kInf;
      push_merged(out, schedule[k].t, end, schedule[k].graph);
    }
    return out;
  }
  const double P = *period;
  const double cycles = std::floor(t_end / P) + 1.0;
  if (cycles * static_cast<double>(schedule.size()) > static_cast<double>(kMaxSwitchingIntervals))
    too_many(cycles * static_cast<double>(schedule.size()));
  const auto n = static_cast<std::uint64_t>(cycles);
  for (std::uint64_t c = 0; c < n; ++c) {
    const double base = static_cast<double>(c) * P;
    for (std::size_t k = 0; k < schedule.size(); ++k) {
      const double start = base + schedule[k].t;
      if (start > t_end && !out.empty()) return out;
      const double end = k + 1 < schedule.size() ? base + schedule[k + 1].t : static_cast<double>(c + 1) * P;
      push_merged(out, start, end, schedule[k].graph);
    }
  }
  return out;
}

std::vector<PeriodInterval> Switching::period_intervals() const {
  std::vector<PeriodInterval> out;
  if (!period) return out;
  for (std::size_t k = 0; k < schedule.size(); ++k) {
    const double end = k + 1 < schedule.size() ? schedule[k + 1].t : *period;
    const double d = end - schedule[k].t;
    if (!out.empty() && out.back().graph == schedule[k].graph) out.back().duration += d;
    else out.push_back({schedule[k].graph, d});
  }
  return out;
}

std::vector<std::size_t> Switching::used_graphs() const {
  std::vector<std::size_t> out;
  if (random) {
    for (std::size_t g = 0; g < graphs.size(); ++g) out.push_back(g);
    return out;
  }
  for (const ScheduleEntry& e : schedule)
    if (std::find(out.begin(), out.end(), e.graph) == out.end()) out.push_back(e.graph);
  return out;
}

std::string Switching::describe() const {
  if (random)
    return "random dwell " + format_significant(random->dwell) + " s, seed " + std::to_string(random->seed) + ", " +
           std::to_string(graphs.size()) + (graphs.size() == 1 ? " graph" : " graphs");
  std::string text = period ? "periodic schedule " : "schedule ";
  const std::size_t shown = std::min<std::size_t>(schedule.size(), 8);
  for (std::size_t k = 0; k < shown; ++k)
    text += (k ? ", " : "") + escape_control(graphs[schedule[k].graph].name) + "@" + format_significant(schedule[k].t);
  if (schedule.size() > shown) text += ", ... (" + std::to_string(schedule.size()) + " entries)";
  if (period) text += ", period " + format_significant(*period) + " s";
  return text;
}

Scenario scenario_with_edges(const Scenario& scenario, std::vector<Edge> edges) {
  Scenario s = scenario;
  s.edges = std::move(edges);
  s.switching.reset();
  return s;
}

Scenario scenario_on_graph(const Scenario& scenario, std::size_t g) {
  return scenario_with_edges(scenario, scenario.switching->graphs.at(g).edges);
}

std::vector<Edge> union_edges(const Switching& switching, const std::vector<std::size_t>& graphs) {
  std::vector<Edge> out;
  std::map<std::pair<int, int>, std::size_t> where;
  for (std::size_t g : graphs)
    for (const Edge& e : switching.graphs.at(g).edges) {
      const auto [it, fresh] = where.emplace(std::pair{e.from, e.to}, out.size());
      if (fresh) out.push_back(e);
      else out[it->second].weight = std::max(out[it->second].weight, e.weight);
    }
  return out;
}

std::vector<Edge> reference_edges(const Scenario& scenario) {
  if (!scenario.switching) return scenario.edges;
  const Switching& sw = *scenario.switching;
  if (!sw.periodic() && !sw.is_random()) return sw.graphs[sw.schedule.back().graph].edges;
  // Weighted average: fraction of time (periodic) or 1/M (random) per graph.
  std::vector<std::pair<std::size_t, double>> parts;
  if (sw.periodic())
    for (const PeriodInterval& iv : sw.period_intervals()) parts.emplace_back(iv.graph, iv.duration / *sw.period);
  else
    for (std::size_t g = 0; g < sw.graphs.size(); ++g) parts.emplace_back(g, 1.0 / static_cast<double>(sw.graphs.size()));
  std::vector<Edge> out;
  std::map<std::pair<int, int>, std::size_t> where;
  for (const auto& [g, share] : parts)
    for (const Edge& e : sw.graphs[g].edges) {
      const auto [it, fresh] = where.emplace(std::pair{e.from, e.to}, out.size());
      if (fresh) out.push_back({e.from, e.to, share * e.weight});
      else out[it->second].weight += share * e.weight;
    }
  return out;
}

Scenario reference_scenario(const Scenario& scenario) {
  if (!scenario.switching) return scenario;
  return scenario_with_edges(scenario, reference_edges(scenario));
}

void require_static_graph(const Scenario& scenario, const std::string& command) {
  if (scenario.switching && !scenario.switching->static_graph)
    throw ScenarioError("edges", command + " needs the top-level \"edges\": the scenario switches topologies "
                        "(\"switching\") and gives none; add \"edges\" equal to one of switching.graphs");
}

}  // namespace formpursuit
