#include "formpursuit/loop/loop_factory.hpp"

#include "formpursuit/core/errors.hpp"
#include "formpursuit/loop/feedforward.hpp"
#include "formpursuit/model/lag.hpp"

#include <stdexcept>

namespace formpursuit {

ClosedLoopSystem assemble_loop(const Scenario& scenario, const GraphAnalysis& graph, const NetworkDesign& design,
                               Coordinates coords, Controller controller) {
  return assemble_loop(std::make_shared<const Scenario>(scenario), std::make_shared<const GraphAnalysis>(graph),
                       std::make_shared<const NetworkDesign>(design), coords, controller);
}

ClosedLoopSystem assemble_loop(std::shared_ptr<const Scenario> scenario, std::shared_ptr<const GraphAnalysis> graph,
                               std::shared_ptr<const NetworkDesign> design, Coordinates coords, Controller controller) {
  if (controller == Controller::robust) return ClosedLoopSystem(std::move(scenario), std::move(graph), std::move(design), coords);
  if (!scenario || !graph || !design) throw std::invalid_argument("assemble_loop: a null scenario, graph or design");
  // The baseline's assembly has no lag states: running it would silently drop the lag.
  if (any_lag(*scenario))
    throw UsageError("--controller feedforward with an inner-loop lag (inner_loop.tau / tau / --tau) is not "
                     "implemented; use --controller robust or --tau 0");
  if (coords != Coordinates::physical)
    throw UsageError("--controller feedforward runs in physical coordinates only; use --coords physical");
  LoopAssembly assembly = feedforward_loop_assembly(*scenario, *graph, *design);
  return ClosedLoopSystem(std::move(scenario), std::move(graph), std::move(design), std::move(assembly));
}

}  // namespace formpursuit
