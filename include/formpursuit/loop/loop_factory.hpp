#pragma once
/// @file
/// The loop factory: the closed loop of a law (`--controller`) in a coordinate system
/// (`--coords`), from the network facts and the design. The one place that knows both laws,
/// so neither ClosedLoopSystem nor a law's assembly has to know the other.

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

}  // namespace formpursuit
