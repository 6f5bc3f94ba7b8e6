#pragma once
/// @file
/// Robust: what `robust` computes, the exact robustness set W_i of every drone on one search
/// range (certify/robustness.hpp explains the method), from a network model prepared once.

#include <functional>
#include <vector>

#include "formpursuit/certify/robustness.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

struct RobustAnalysis {
  RobustnessOptions options;          ///< the search range and tolerances used
  NetworkModel model;                 ///< graph, design and one evaluator per drone
  std::vector<RobustnessSet> sets;    ///< W_i, indexed like Scenario::drones
};

/// prepare_network_model, then robustness_set for every drone.
/// @throws UsageError for an invalid range; ScenarioError, DesignError as prepare_network_model.
RobustAnalysis robust_analysis(const Scenario& scenario, const RobustnessOptions& options = {});

/// The same, reporting progress(drones done, drones) after each drone's W_i (a progress
/// display, core/progress.hpp; an empty function reports nothing).
RobustAnalysis robust_analysis(const Scenario& scenario, const RobustnessOptions& options,
                               const std::function<void(double, double)>& progress);

}  // namespace formpursuit
