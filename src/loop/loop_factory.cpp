#include "formpursuit/loop/loop_factory.hpp"

#include "formpursuit/core/errors.hpp"
#include "formpursuit/loop/feedforward.hpp"

namespace formpursuit {

ClosedLoopSystem assemble_loop(const Scenario& scenario, const GraphAnalysis& graph, const NetworkDesign& design,
                               Coordinates coords, Controller controller) {
  if (controller == Controller::robust) return ClosedLoopSystem(scenario, graph, design, coords);
  if (coords != Coordinates::physical)
    throw UsageError("--controller feedforward runs in physical coordinates only; use --coords physical");
  return ClosedLoopSystem(scenario, graph, design, feedforward_loop_assembly(scenario, graph, design));
}

}  // namespace formpursuit
