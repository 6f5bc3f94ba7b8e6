#include "formpursuit/certify/lag.hpp"

#include <algorithm>
#include <cmath>

#include "formpursuit/design/lag.hpp"
#include "formpursuit/model/lag.hpp"
#include "formpursuit/numerics/affine_family.hpp"
#include "formpursuit/numerics/spectral.hpp"

namespace formpursuit {

LagMargin lag_margin(const DroneDesign& design, double k_nominal, double w) {
  // N_i(w) + s D_i: at tau = 1, Abar_ci(w, 1) = N_i(w) + D_i.
  const Eigen::MatrixXd D = lag_inverse_tau_term(design);
  const Eigen::MatrixXd N = Abar_c_lag(design, k_nominal, w, 1.0) - D;
  const AbscissaEvaluator family(split_axis_blocks(N, D, design.imodel.m, true));
  std::vector<double> all;
  for (const auto& block : family.blocks()) {
    const std::vector<double> c = imaginary_axis_crossings(block);
    all.insert(all.end(), c.begin(), c.end());
  }
  std::sort(all.begin(), all.end());
  LagMargin m;
  // Positive cuts only (s = 0 is tau = inf), a cluster within 1e-11 (1 + s) kept once: the same
  // crossing found by both pencils (the clustering of robustness_set).
  for (double s : all) {
    if (!(s > 1e-12) || !std::isfinite(s)) continue;
    if (!m.cuts.empty() && std::abs(s - m.cuts.back()) <= 1e-11 * (1.0 + s)) continue;
    m.cuts.push_back(s);
  }
  const auto hurwitz = [&](double s) { return is_hurwitz(family.abscissa(s)); };
  // The small-lag piece (s above every cut): sigma(Abar_ci(w)) plus three eigenvalues ~ -s.
  const double top = m.cuts.empty() ? 1.0 : 2.0 * m.cuts.back() + 1.0;
  if (!hurwitz(top)) {
    m.tau_max = 0.0;
    return m;
  }
  for (std::size_t k = m.cuts.size(); k-- > 0;) {
    const double below = k == 0 ? 0.5 * m.cuts[0] : 0.5 * (m.cuts[k - 1] + m.cuts[k]);
    if (!hurwitz(below)) {
      m.tau_max = 1.0 / m.cuts[k];
      return m;
    }
  }
  return m;  // unbounded
}

std::vector<DroneLag> certify_lag(const Scenario& scenario, const NetworkCertificate& certificate,
                                  const RobustnessOptions& options) {
  std::vector<DroneLag> out;
  for (std::size_t i = 0; i < scenario.drones.size(); ++i) {
    const Drone& d = scenario.drones[i];
    const DroneDesign& design = certificate.design.drones.at(i);
    DroneLag l;
    l.id = d.id;
    l.tau = drone_lag(scenario, i);
    l.margin = lag_margin(design, d.k_nominal, d.w);
    l.set = robustness_set(drone_abscissa_evaluator(design, d.k_nominal, l.tau), options);
    out.push_back(std::move(l));
  }
  return out;
}

}  // namespace formpursuit
