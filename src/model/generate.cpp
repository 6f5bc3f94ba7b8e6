#include "formpursuit/model/generate.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <numbers>
#include <sstream>
#include <vector>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/ranges.hpp"

namespace formpursuit {

// generate --drones is read by the range table: its bound is this one.
static_assert(ranges::generate_drones.hi == static_cast<std::uint64_t>(kMaxGeneratedDrones));
namespace {

using Json = nlohmann::ordered_json;

constexpr double kOmega = 0.5;  // the paper's formation angular rate (rad/s)
const double kTarget0[6] = {100, 0, 300, 0, 10, 0};

/// Rounds toward zero to `digits` decimals, so a bound |x| <= b survives the rounding and
/// the file stays short.
double truncate(double x, double digits) {
  const double scale = std::pow(10.0, digits);
  return std::trunc(x * scale) / scale;
}

void validate(const GenerateOptions& o) {
  if (o.drones < 1) throw UsageError("--drones must be at least 1, got " + std::to_string(o.drones));
  if (o.drones > kMaxGeneratedDrones)
    throw UsageError("--drones must be at most " + std::to_string(kMaxGeneratedDrones) + " (the scenario file alone would be " +
                     std::to_string(o.drones / 2500) + " MB; a 100,000-drone simulation needs 4 GB), got " +
                     std::to_string(o.drones));
  if (o.seers < 1 || o.seers > o.drones)
    throw UsageError("--seers must lie in [1, " + std::to_string(o.drones) + "] (the number of drones), got " +
                     std::to_string(o.seers));
  if (o.window < 1) throw UsageError("window must be at least 1, got " + std::to_string(o.window));
  if (o.max_in_degree < 1) throw UsageError("max in-degree must be at least 1, got " + std::to_string(o.max_in_degree));
  if (!(o.w_fraction >= 0.0 && o.w_fraction < 1.0)) throw UsageError("w fraction must lie in [0, 1)");
}

/// Seer ids 1 + floor(k N / S), k = 0 .. S-1: distinct because N / S >= 1.
std::vector<bool> seer_flags(int n, int s) {
  std::vector<bool> seer(static_cast<std::size_t>(n) + 1, false);
  for (int k = 0; k < s; ++k) seer[static_cast<std::size_t>(1 + static_cast<long long>(k) * n / s)] = true;
  return seer;
}

/// The lattice of GeneratedGraph::lattice: side c and the coordinates of drone `id`.
struct Lattice {
  int side{1};
  explicit Lattice(int n) {
    while (static_cast<long long>(side) * side * side < n) ++side;
  }
  std::array<int, 3> point(int id) const {
    const int q = id - 1;
    return {q % side, (q / side) % side, q / (side * side)};
  }
};

constexpr double kLatticeSpacing = 10.0;  // m

/// Lattice in-neighbours of drone `id`: its lower neighbour along x, y, z (those that exist).
std::vector<int> lattice_neighbours(int id, const Lattice& lattice, int max_in_degree) {
  const std::array<int, 3> a = lattice.point(id);
  const int stride[3] = {1, lattice.side, lattice.side * lattice.side};
  std::vector<int> from;
  for (int axis = 0; axis < 3; ++axis)
    if (a[static_cast<std::size_t>(axis)] > 0 && static_cast<int>(from.size()) < max_in_degree)
      from.push_back(id - stride[axis]);
  return from;
}

/// In-neighbours of drone `id`: id - 1, then 1-2 distinct random ids in [id - window, id - 2].
std::vector<int> in_neighbours(int id, const GenerateOptions& o, SplitMix64& rng) {
  std::vector<int> from;
  if (id == 1) return from;
  from.push_back(id - 1);
  std::vector<int> pool;
  for (int j = std::max(1, id - o.window); j <= id - 2; ++j) pool.push_back(j);
  const int wanted = 1 + static_cast<int>(rng.below(2));
  const int extra = std::min({wanted, o.max_in_degree - 1, static_cast<int>(pool.size())});
  for (int k = 0; k < extra; ++k) {  // partial Fisher-Yates: distinct picks
    const std::size_t pick = k + rng.below(pool.size() - static_cast<std::size_t>(k));
    std::swap(pool[static_cast<std::size_t>(k)], pool[pick]);
    from.push_back(pool[static_cast<std::size_t>(k)]);
  }
  return from;
}

/// The formation offset h_i(0): a point of a circle (window) or the drone's lattice point.
std::array<double, 3> formation_offset(int id, int n, double radius, const GenerateOptions& o) {
  if (o.graph == GeneratedGraph::lattice) {
    const Lattice lattice(n);
    const std::array<int, 3> a = lattice.point(id);
    const double centre = 0.5 * (lattice.side - 1);
    std::array<double, 3> h{};
    for (std::size_t k = 0; k < 3; ++k) h[k] = kLatticeSpacing * (a[k] - centre);
    return h;
  }
  const double angle = 2.0 * std::numbers::pi * (id - 1) / n;
  return {truncate(radius * std::cos(angle), 3), 0.0, truncate(radius * std::sin(angle), 3)};
}

Json drone_json(int id, int n, bool seer, SplitMix64& rng, const GenerateOptions& o) {
  const double k_nominal = truncate(rng.uniform(0.5, 4.0), 3);
  const double w = truncate(o.w_fraction * k_nominal * rng.uniform(-1.0, 1.0), 4);
  const double radius = rng.uniform(50.0, 150.0);  // drawn in both modes: same stream
  const std::array<double, 3> h0 = formation_offset(id, n, radius, o);
  Json p0 = Json::array();
  for (int a = 0; a < 3; ++a) p0.push_back(truncate(kTarget0[a] + h0[a] + rng.uniform(-50.0, 50.0), 3));
  Json d;
  d["id"] = id;
  d["k_nominal"] = k_nominal;
  d["w"] = w;
  d["sees_target"] = seer;
  d["p0"] = p0;
  d["v0"] = Json::array({0, 0, 0});
  d["formation"] = {{"Phi", Json::array({Json::array({0, 0, -kOmega}), Json::array({0, 0, 0}), Json::array({kOmega, 0, 0})})},
                    {"phi", Json::array({Json::array({1, 0, 0}), Json::array({0, 1, 0}), Json::array({0, 0, 1})})},
                    {"h0", Json::array({h0[0], h0[1], h0[2]})}};
  return d;
}

const char* kTail =
    "  \"gains\": { \"mu_eta\": 3, \"mu_theta\": 20 },\n"
    "  \"design\": {\n"
    "    \"controller_poles\": [-0.5, -0.6, -0.7, -0.8, -0.9, -1.0, -1.1, -1.2, -1.3,\n"
    "                         -1.4, -1.5, -1.6, -1.7, -1.8, -1.9, -2.0, -2.1, -2.2],\n"
    "    \"observer_poles\": [-1, -2, -2.5, -3, -3.5, -4]\n"
    "  },\n"
    "  \"initial\": { \"eta\": 0, \"theta\": 0, \"z\": 0 },\n"
    "  \"simulation\": { \"t_end\": 60, \"dt\": 0.05, \"rtol\": 1e-10, \"atol\": 1e-10 }\n"
    "}\n";

}  // namespace

// The table's names are string literals, so the view is null-terminated.
const char* to_string(GeneratedGraph graph) { return enum_name(graph).data(); }

std::string generate_scenario_text(const GenerateOptions& options) {
  validate(options);
  const int n = options.drones;
  const std::vector<bool> seer = seer_flags(n, options.seers);
  SplitMix64 rng(options.seed);
  std::ostringstream out;
  const bool lattice = options.graph == GeneratedGraph::lattice;
  out << "// Generated by `formpursuit generate --drones " << n << " --seers " << options.seers << " --seed "
      << options.seed << (lattice ? " --graph lattice" : "") << (options.undirected ? " --undirected" : "")
      << "`: a local " << (options.undirected ? "undirected" : "acyclic") << " graph (";
  if (lattice) out << "lattice of side " << Lattice(n).side;
  else out << "window " << options.window;
  out << ", in-degree <= " << options.max_in_degree << "), drone 1 the root seer.\n{\n  \"name\": \"generated-n" << n
      << "-s" << options.seers << "-seed" << options.seed << (lattice ? "-lattice" : "")
      << (options.undirected ? "-undirected" : "") << "\",\n"
      << "  \"target\": { \"order\": 1, \"state0\": [100, 0, 300, 0, 10, 0] },\n  \"drones\": [\n";
  Json edges = Json::array();
  for (int id = 1; id <= n; ++id) {
    out << "    " << drone_json(id, n, seer[static_cast<std::size_t>(id)], rng, options).dump()
        << (id < n ? ",\n" : "\n");
    const std::vector<int> from = lattice ? lattice_neighbours(id, Lattice(n), options.max_in_degree)
                                          : in_neighbours(id, options, rng);
    for (int j : from) {
      edges.push_back({{"from", j}, {"to", id}, {"weight", 1}});
      if (options.undirected) edges.push_back({{"from", id}, {"to", j}, {"weight", 1}});
    }
  }
  out << "  ],\n  \"edges\": [\n";
  for (std::size_t k = 0; k < edges.size(); ++k)
    out << "    " << edges[k].dump() << (k + 1 < edges.size() ? ",\n" : "\n");
  out << "  ],\n" << kTail;
  return out.str();
}

Scenario generate_scenario(const GenerateOptions& options) {
  return parse_scenario(generate_scenario_text(options), "generated scenario");
}

}  // namespace formpursuit
