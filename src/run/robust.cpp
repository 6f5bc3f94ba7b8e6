#include "formpursuit/run/robust.hpp"

namespace formpursuit {

RobustAnalysis robust_analysis(const Scenario& scenario, const RobustnessOptions& options) {
  return robust_analysis(scenario, options, {});
}

RobustAnalysis robust_analysis(const Scenario& scenario, const RobustnessOptions& options,
                               const std::function<void(double, double)>& progress) {
  RobustAnalysis a{options, prepare_network_model(scenario), {}};
  a.sets.reserve(a.model.drones.size());
  const auto total = static_cast<double>(a.model.drones.size());
  for (const auto& evaluator : a.model.drones) {
    a.sets.push_back(robustness_set(evaluator, options));
    if (progress) progress(static_cast<double>(a.sets.size()), total);
  }
  return a;
}

}  // namespace formpursuit
