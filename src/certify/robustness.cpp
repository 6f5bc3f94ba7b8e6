#include "formpursuit/certify/robustness.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/model/switching.hpp"
#include "formpursuit/design/closed_loop.hpp"
#include "formpursuit/design/lag.hpp"
#include "formpursuit/model/lag.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/numerics/spectral.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXd;
constexpr double kEps = std::numeric_limits<double>::epsilon();

// ---------------------------------------------------------------------------------------
// Robustness set helpers

// Sorted cuts inside (lo, hi), a cluster of values closer than 1e-11 (1 + |w|) kept once
// (the same crossing found by both pencils), and none that close to an edge (the sliver
// between would have a test point in the rounding noise).
std::vector<double> clustered_cuts(std::vector<double> all, double lo, double hi) {
  auto close = [](double a, double b) { return std::abs(a - b) <= 1e-11 * (1.0 + std::abs(a)); };
  std::sort(all.begin(), all.end());
  std::vector<double> cuts;
  for (double c : all) {
    if (!(c > lo && c < hi) || close(c, lo) || close(c, hi)) continue;
    if (!cuts.empty() && close(cuts.back(), c)) continue;
    cuts.push_back(c);
  }
  return cuts;
}

// Bisection on the sign of the abscissa between a Hurwitz point and a non-Hurwitz one;
// returns the Hurwitz end of the final bracket (|bracket| <= tolerance / 2).
double polish_endpoint(const AbscissaEvaluator& ev, double inside, double outside, double tolerance) {
  while (std::abs(inside - outside) > 0.5 * tolerance) {
    const double mid = 0.5 * (inside + outside);
    if (mid == inside || mid == outside) break;  // adjacent doubles: as close as it gets
    (ev.abscissa(mid) < 0.0 ? inside : outside) = mid;
  }
  return inside;
}

struct Minimum {
  double w{0.0};
  double value{std::numeric_limits<double>::infinity()};
};

// Golden-section search for the minimum of the abscissa on [a, b] (a small bracket around
// the best dense sample, where the function is assumed unimodal).
Minimum golden_minimum(const AbscissaEvaluator& ev, double a, double b) {
  const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - ratio * (b - a), x2 = a + ratio * (b - a);
  double f1 = ev.abscissa(x1), f2 = ev.abscissa(x2);
  for (int it = 0; it < 60 && (b - a) > 1e-13 * (1.0 + std::abs(a)); ++it) {
    if (f1 < f2) {
      b = x2, x2 = x1, f2 = f1;
      x1 = b - ratio * (b - a), f1 = ev.abscissa(x1);
    } else {
      a = x1, x1 = x2, f1 = f2;
      x2 = a + ratio * (b - a), f2 = ev.abscissa(x2);
    }
  }
  return f1 < f2 ? Minimum{x1, f1} : Minimum{x2, f2};
}

// The largest -abscissa on [lo, hi]: dense samples, then golden section around the best.
Minimum interval_minimum(const AbscissaEvaluator& ev, double lo, double hi, int samples) {
  const int k = std::max(samples, 3);
  std::vector<double> w(static_cast<std::size_t>(k));
  Minimum best;
  std::size_t at = 0;
  for (std::size_t j = 0; j < w.size(); ++j) {
    w[j] = j + 1 == w.size() ? hi : lo + (hi - lo) * static_cast<double>(j) / static_cast<double>(k - 1);
    const double a = ev.abscissa(w[j]);
    if (a < best.value) best = {w[j], a}, at = j;
  }
  const Minimum refined = golden_minimum(ev, w[at == 0 ? 0 : at - 1], w[std::min(at + 1, w.size() - 1)]);
  return refined.value < best.value ? refined : best;
}

// Rounding level of an abscissa evaluation at w: eigenvalues are backward stable, so
// their real parts are known to about eps ||A(w)|| (times a modest constant).
double abscissa_noise(const AbscissaEvaluator& ev, double w) {
  double norm = 1.0;
  for (const auto& b : ev.blocks()) norm = std::max(norm, b.at(w).norm());
  return 1e3 * kEps * norm;
}

}  // namespace

// ---------------------------------------------------------------------------------------

std::vector<Index> axis_indices(int m, int axis, bool lag) {
  if (axis < 0 || axis > 2 || m < 0) throw std::invalid_argument("axis_indices: axis must be 0, 1 or 2 and m >= 0");
  std::vector<Index> idx{axis, 3 + axis, 6 + axis, 9 + axis};
  for (int j = 0; j < m; ++j) idx.push_back(12 + axis * m + j);
  if (lag) idx.push_back(12 + 3 * m + axis);
  return idx;
}

MatrixXd principal_submatrix(const Eigen::Ref<const MatrixXd>& M, const std::vector<Index>& indices) {
  const auto n = static_cast<Index>(indices.size());
  MatrixXd S(n, n);
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) S(i, j) = M(indices[static_cast<std::size_t>(i)], indices[static_cast<std::size_t>(j)]);
  return S;
}

std::vector<AffineFamily> drone_axis_blocks(const DroneDesign& design, double k_nominal, double tau) {
  if (tau == 0.0) return split_axis_blocks(Abar_c(design, k_nominal, 0.0), Abar_c_derivative(design), design.imodel.m, false);
  return split_axis_blocks(Abar_c_lag(design, k_nominal, 0.0, tau), Abar_c_lag_derivative(design, tau), design.imodel.m,
                           true);
}

std::vector<AffineFamily> split_axis_blocks(const MatrixXd& A0, const MatrixXd& E, int m, bool lag) {
  std::vector<int> axis_of(static_cast<std::size_t>(A0.rows()), -1);
  for (int a = 0; a < 3; ++a)
    for (Index i : axis_indices(m, a, lag)) axis_of[static_cast<std::size_t>(i)] = a;
  for (Index i = 0; i < A0.rows(); ++i)
    for (Index j = 0; j < A0.cols(); ++j)
      if (axis_of[static_cast<std::size_t>(i)] != axis_of[static_cast<std::size_t>(j)] &&
          (A0(i, j) != 0.0 || E(i, j) != 0.0))
        return {AffineFamily{A0, E}};  // coupled axes: one block (correct, only slower)
  std::vector<AffineFamily> blocks;
  for (int a = 0; a < 3; ++a) {
    const auto idx = axis_indices(m, a, lag);
    blocks.push_back({principal_submatrix(A0, idx), principal_submatrix(E, idx)});
  }
  return blocks;
}

AbscissaEvaluator drone_abscissa_evaluator(const DroneDesign& design, double k_nominal, double tau) {
  return AbscissaEvaluator(drone_axis_blocks(design, k_nominal, tau));
}

bool RobustnessSet::contains(double w) const {
  return std::any_of(intervals.begin(), intervals.end(), [w](const RobustInterval& i) { return i.lo <= w && w <= i.hi; });
}

namespace {

// The pieces between consecutive breakpoints (w_min, the cuts, w_max), each decided by one
// test at its midpoint.
struct Pieces {
  std::vector<double> mid;
  std::vector<char> hurwitz;
  std::size_t size() const { return mid.size(); }
};

Pieces test_pieces(const AbscissaEvaluator& ev, const std::vector<double>& cuts, double w_min, double w_max) {
  std::vector<double> breaks{w_min};
  breaks.insert(breaks.end(), cuts.begin(), cuts.end());
  breaks.push_back(w_max);
  Pieces p;
  p.mid.resize(breaks.size() - 1);
  p.hurwitz.resize(breaks.size() - 1);
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.mid[k] = 0.5 * (breaks[k] + breaks[k + 1]);
    p.hurwitz[k] = is_hurwitz(ev.abscissa(p.mid[k]));
  }
  return p;
}

// Maximal runs of Hurwitz pieces (merged across touching cuts), endpoints polished.
std::vector<RobustInterval> hurwitz_runs(const AbscissaEvaluator& ev, const Pieces& p, const RobustnessOptions& o) {
  std::vector<RobustInterval> raw;
  for (std::size_t s = 0; s < p.size();) {
    if (!p.hurwitz[s]) {
      ++s;
      continue;
    }
    std::size_t e = s;
    while (e + 1 < p.size() && p.hurwitz[e + 1]) ++e;
    RobustInterval iv;
    iv.lo_at_edge = s == 0;
    iv.hi_at_edge = e + 1 == p.size();
    iv.lo = iv.lo_at_edge ? o.w_min : polish_endpoint(ev, p.mid[s], p.mid[s - 1], o.endpoint_tolerance);
    iv.hi = iv.hi_at_edge ? o.w_max : polish_endpoint(ev, p.mid[e], p.mid[e + 1], o.endpoint_tolerance);
    raw.push_back(iv);
    s = e + 1;
  }
  return raw;
}

// A gap below the tolerance is a touching point the cut clustering split: merge.
std::vector<RobustInterval> merge_touching(const std::vector<RobustInterval>& raw, double tolerance) {
  std::vector<RobustInterval> merged;
  for (const auto& iv : raw) {
    if (!merged.empty() && iv.lo - merged.back().hi <= tolerance) {
      merged.back().hi = iv.hi;
      merged.back().hi_at_edge = iv.hi_at_edge;
    } else {
      merged.push_back(iv);
    }
  }
  return merged;
}

// Each interval's margin; intervals narrower than the resolution or with no margin above
// rounding are dropped: slivers that rounding made look Hurwitz, not intervals of W.
std::vector<RobustInterval> with_margins(const AbscissaEvaluator& ev, std::vector<RobustInterval> intervals,
                                         const RobustnessOptions& o) {
  std::vector<RobustInterval> kept;
  for (auto& iv : intervals) {
    const Minimum best = interval_minimum(ev, iv.lo, iv.hi, o.margin_samples);
    iv.margin = -best.value;
    iv.w_at_margin = best.w;
    if (iv.hi - iv.lo >= o.endpoint_tolerance && iv.margin > abscissa_noise(ev, best.w)) kept.push_back(iv);
  }
  return kept;
}

}  // namespace

RobustnessSet robustness_set(const AbscissaEvaluator& ev, const RobustnessOptions& o) {
  if (!(std::isfinite(o.w_min) && std::isfinite(o.w_max) && o.w_min < o.w_max))
    throw UsageError("the w search range must be finite with w-min < w-max, got [" + std::to_string(o.w_min) + ", " +
                     std::to_string(o.w_max) + "]");
  RobustnessSet set;
  set.w_min = o.w_min;
  set.w_max = o.w_max;
  std::vector<double> all;
  for (const auto& b : ev.blocks()) {
    const auto c = imaginary_axis_crossings(b);
    all.insert(all.end(), c.begin(), c.end());
  }
  set.cuts = clustered_cuts(std::move(all), o.w_min, o.w_max);
  const Pieces pieces = test_pieces(ev, set.cuts, o.w_min, o.w_max);
  set.intervals = with_margins(ev, merge_touching(hurwitz_runs(ev, pieces, o), o.endpoint_tolerance), o);
  return set;
}

// ---------------------------------------------------------------------------------------
// Network

namespace {

// The model from the network facts and design of `scenario`: one evaluator per drone, each
// nominal Abar_ci(0) checked, and the sufficient bound 1 / delta(L1).
NetworkModel assemble_network_model(const Scenario& scenario, GraphAnalysis graph, NetworkDesign design) {
  NetworkModel model;
  model.scenario = scenario;
  model.graph = std::move(graph);
  model.design = std::move(design);
  for (std::size_t i = 0; i < scenario.drones.size(); ++i) {
    const double tau = drone_lag(scenario, i);
    model.drones.push_back(drone_abscissa_evaluator(model.design.drones[i], scenario.drones[i].k_nominal, tau));
    // The nominal guarantee is the lag-free Abar_ci(0)'s (model.md section 6).
    require_nominal_hurwitz(scenario.drones[i],
                            tau == 0.0 ? model.drones.back().abscissa(0.0)
                                       : drone_abscissa_evaluator(model.design.drones[i], scenario.drones[i].k_nominal)
                                             .abscissa(0.0));
  }
  model.mu_theta_bound = 1.0 / model.graph.delta_L1;
  return model;
}

}  // namespace

NetworkModel prepare_network_model(const Scenario& scenario) {
  // robust, sweep and montecarlo evaluate one static graph: the file's top-level edges.
  if (scenario.switching) {
    require_static_graph(scenario, "robust, sweep and montecarlo evaluate one static graph, so this command");
    return prepare_network_model(scenario_with_edges(scenario, scenario.edges));
  }
  GraphAnalysis graph = analyze_graph(scenario);
  require_assumptions(graph);
  NetworkModel model = assemble_network_model(scenario, std::move(graph), design_network(scenario));
  model.nominal = certify_nominal(scenario, model.graph, model.design);
  model.mu_theta_threshold = model.nominal.mu_theta_threshold;
  return model;
}

NetworkModel prepare_network_model(const Scenario& scenario, const NetworkCertificate& certificate) {
  NetworkModel model = assemble_network_model(scenario, certificate.graph, certificate.design);
  model.mu_theta_threshold = certificate.mu_theta_threshold;
  model.nominal.target_order = scenario.target.order;
  model.nominal.mu_theta_threshold = certificate.mu_theta_threshold;
  for (std::size_t i = 0; i < certificate.drones.size() && i < scenario.drones.size(); ++i) {
    const DroneCertificate& d = certificate.drones[i];
    model.nominal.drones.push_back({scenario.drones[i].k_nominal, d.eigenvalues_nominal, d.abscissa_nominal, d.placement_error});
  }
  return model;
}

double model_theta_error_abscissa(const NetworkModel& model, double mu_theta) {
  return theta_error_abscissa(model.graph.L1_eigenvalues, model.design.riccati, model.scenario.target.order, mu_theta);
}

double model_consensus_abscissa(const NetworkModel& model, double mu_eta) {
  return consensus_abscissa(model.graph, mu_eta);
}

NetworkAbscissa combine_network_abscissa(std::vector<double> drone_abscissas, double theta_error, double consensus) {
  NetworkAbscissa n;
  n.drones = std::move(drone_abscissas);
  n.theta_error = theta_error;
  n.consensus = consensus;
  std::vector<double> blocks{theta_error, consensus};
  blocks.insert(blocks.end(), n.drones.begin(), n.drones.end());
  n.network = max_abscissa(blocks);
  return n;
}

NetworkAbscissa network_abscissa(const NetworkModel& model, std::span<const double> w, double mu_eta,
                                 double mu_theta) {
  if (w.size() != model.size())
    throw std::invalid_argument("network_abscissa: expected " + std::to_string(model.size()) + " values of w");
  std::vector<double> drones(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) drones[i] = model.drones[i].abscissa(w[i]);
  return combine_network_abscissa(std::move(drones), model_theta_error_abscissa(model, mu_theta),
                                  model_consensus_abscissa(model, mu_eta));
}

Scenario with_parameters(const Scenario& scenario, std::span<const double> w, double mu_eta, double mu_theta) {
  if (w.size() != scenario.drones.size())
    throw std::invalid_argument("with_parameters: expected " + std::to_string(scenario.drones.size()) + " values of w");
  Scenario s = scenario;
  for (std::size_t i = 0; i < w.size(); ++i) s.drones[i].w = w[i];
  s.gains.mu_eta = mu_eta;
  s.gains.mu_theta = mu_theta;
  return s;
}


}  // namespace formpursuit
