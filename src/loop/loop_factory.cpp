#include "formpursuit/loop/loop_factory.hpp"

#include "formpursuit/core/errors.hpp"
#include "formpursuit/loop/feedforward.hpp"
#include "formpursuit/model/lag.hpp"

namespace formpursuit {

ClosedLoopSystem assemble_loop(const Scenario& scenario, const GraphAnalysis& graph, const NetworkDesign& design,
                               Coordinates coords, Controller controller) {
  if (controller == Controller::robust) return ClosedLoopSystem(scenario, graph, design, coords);
  // The baseline's assembly has no lag states: running it would silently drop the lag.
  if (any_lag(scenario))
    throw UsageError("--controller feedforward with an inner-loop lag (inner_loop.tau / tau / --tau) is not "
                     "implemented; use --controller robust or --tau 0");
  if (coords != Coordinates::physical)
    throw UsageError("--controller feedforward runs in physical coordinates only; use --coords physical");
  return ClosedLoopSystem(scenario, graph, design, feedforward_loop_assembly(scenario, graph, design));
}

}  // namespace formpursuit
