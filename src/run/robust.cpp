#include "formpursuit/run/robust.hpp"

namespace formpursuit {

RobustAnalysis robust_analysis(const Scenario& scenario, const RobustnessOptions& options) {
  RobustAnalysis a{options, prepare_network_model(scenario), {}};
  a.sets.reserve(a.model.drones.size());
  for (const auto& evaluator : a.model.drones) a.sets.push_back(robustness_set(evaluator, options));
  return a;
}

}  // namespace formpursuit
