#pragma once
/// @file
/// The loop factory: the closed loop of a law (`--controller`) in a coordinate system
/// (`--coords`), from the network facts and the design. The one place that knows both laws,
/// so neither ClosedLoopSystem nor a law's assembly has to know the other.

#include <memory>

#include "formpursuit/design/design.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/loop/layout.hpp"
#include "formpursuit/model/scenario.hpp"
#include "formpursuit/network/graph.hpp"

namespace formpursuit {

/// robust: ClosedLoopSystem(robust_loop_assembly(..., coords)); feedforward: the baseline of
/// model.md section 8 (feedforward_loop_assembly), physical coordinates only.
/// @throws UsageError for the feedforward controller in error coordinates.
/// @throws NumericalError (robust, error coordinates) if a regulator equation is singular.
ClosedLoopSystem assemble_loop(const Scenario& scenario, const GraphAnalysis& graph, const NetworkDesign& design,
                               Coordinates coords, Controller controller = Controller::robust);

/// The same loop on shared stages: the loop holds these objects instead of copies (the
/// simulate pipeline hands it the certificate's graph and design).
/// @throws std::invalid_argument for a null stage; otherwise as above.
ClosedLoopSystem assemble_loop(std::shared_ptr<const Scenario> scenario, std::shared_ptr<const GraphAnalysis> graph,
                               std::shared_ptr<const NetworkDesign> design, Coordinates coords,
                               Controller controller = Controller::robust);

}  // namespace formpursuit
