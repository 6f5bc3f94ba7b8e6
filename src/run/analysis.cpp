#include "formpursuit/run/analysis.hpp"

#include <cmath>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/lag.hpp"
#include "formpursuit/model/ranges.hpp"
#include "formpursuit/model/switching.hpp"

namespace formpursuit {

Analysis analyze(const Scenario& scenario, const AnalysisOptions& options) {
  if (options.sample_period)
    if (const auto why = range_violation(ranges::sample_period, *options.sample_period))
      throw UsageError("--sample-period: " + *why);
  if (scenario.switching) {
    if (options.sample_period)
      throw UsageError("--sample-period with switching topologies is not implemented yet; omit --sample-period");
    const Scenario reference = reference_scenario(scenario);
    Analysis a = analyze(reference, options);
    a.switched = certify_switching(scenario, a.certificate.design.riccati, a.certificate.drones);
    return a;
  }
  Analysis a{certify_network(scenario, options.threads), {}, std::nullopt, std::nullopt, {}};
  if (any_lag(scenario)) a.lag = certify_lag(scenario, a.certificate);
  a.baseline.drones = feedforward_steady_errors(scenario, a.certificate.design);
  a.baseline.abscissa = feedforward_abscissa(scenario, a.certificate);
  if (options.sample_period)
  {
    a.sampled = SampledAnalysis{sampled_stability(scenario, a.certificate, *options.sample_period),
                                largest_stable_period(scenario, a.certificate), std::nullopt, false};
    if (scenario.links) {
      a.sampled->delay = delay_margin(scenario, a.certificate, *options.sample_period, scenario.links->delay_samples);
      a.sampled->delay_loss_ignored = scenario.links->loss > 0.0;
    }
  }
  return a;
}

}  // namespace formpursuit
