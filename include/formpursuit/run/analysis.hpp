#pragma once
/// @file
/// Analysis: everything `analyze` reports, computed once from the scenario: the certificate
/// (graph facts, design, per-drone and network checks), the feedforward baseline's predicted
/// steady error (model.md section 8) and, on request, the sampled-data law's stability
/// (section 9). io/report.hpp writes it as text and JSON.

#include <optional>
#include <vector>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/certify/lag.hpp"
#include "formpursuit/certify/switched.hpp"
#include "formpursuit/loop/feedforward.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "formpursuit/loop/unreliable_links.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// The baseline law of model.md section 8 on the scenario's design.
struct FeedforwardBaseline {
  double abscissa{0.0};                       ///< feedforward_abscissa: < 0 means it converges
  std::vector<FeedforwardSteadyError> drones;  ///< indexed like Scenario::drones
};

/// The sampled-data law at one period T.
struct SampledAnalysis {
  SampledStability stability;         ///< radii at T
  double largest_stable_period{0.0};  ///< s; +inf if none is found up to 100 s
  /// With the scenario's `links` block: rho(T, d) of the delayed loop (d = links.delay_samples,
  /// loss ignored: the radius is the lossless loop's) and the delay margin d_max(T).
  std::optional<DelayMargin> delay;
  bool delay_loss_ignored{false};  ///< links.loss > 0: the lossy loop is time-varying, no exact radius
};

struct AnalysisOptions {
  std::optional<double> sample_period;  ///< T of `--sample-period`; none: no sampled analysis
  unsigned threads{0};                  ///< per-drone certification workers; 0: every core
};

struct Analysis {
  NetworkCertificate certificate;
  FeedforwardBaseline baseline;
  std::optional<SampledAnalysis> sampled;
  /// A switching scenario's certificate (model.md section 10); `certificate` and `baseline`
  /// are then those of the reference graph (model/switching.hpp reference_scenario).
  std::optional<SwitchedCertificate> switched;
  /// With an inner-loop lag (some tau_i > 0, model.md section 12): per drone tau_max and
  /// W_i(tau_i) (certify/lag.hpp); empty without a lag.
  std::vector<DroneLag> lag;
};

/// Runs `analyze`: certify_network, the feedforward baseline and the sampled analysis.
/// @throws UsageError if the sample period is not a positive finite number (or below
///         kMinSamplePeriod, sampled_stability).
/// @throws UsageError for a sample period with a switching scenario (not implemented).
/// @throws ScenarioError, DesignError as certify_network.
Analysis analyze(const Scenario& scenario, const AnalysisOptions& options = {});

}  // namespace formpursuit
