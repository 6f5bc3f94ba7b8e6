// The loop shares the earlier stages instead of copying them (issue 15 item 4a,
// docs/performance.md section 15): ClosedLoopSystem on shared scenario / graph / design gives
// the same loop as the copying constructors, stays valid after the caller's objects are gone,
// and the simulate pipeline holds one design (the certificate's). --klu-ordering: amd agrees
// with colamd to the integrator's tolerance, and the default is the option absent bit for bit.

#include <gtest/gtest.h>

#include <cstring>
#include <memory>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/design/design.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/loop/loop_factory.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/ode/integrate.hpp"
#include "formpursuit/run/output_sink.hpp"
#include "formpursuit/run/simulate_request.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using Eigen::VectorXd;

Scenario shared_stages_scenario() { return test::generated_scenario(12, 2, 5); }

/// Bit-for-bit equality of two CSR matrices (pattern and values).
void shared_stages_same_csr(const SparseMatrixCSR& a, const SparseMatrixCSR& b) {
  ASSERT_EQ(a.rows(), b.rows());
  ASSERT_EQ(a.cols(), b.cols());
  ASSERT_EQ(a.nonZeros(), b.nonZeros());
  const auto n = static_cast<std::size_t>(a.nonZeros());
  EXPECT_EQ(std::memcmp(a.outerIndexPtr(), b.outerIndexPtr(), sizeof(*a.outerIndexPtr()) * static_cast<std::size_t>(a.rows() + 1)), 0);
  EXPECT_EQ(std::memcmp(a.innerIndexPtr(), b.innerIndexPtr(), sizeof(*a.innerIndexPtr()) * n), 0);
  EXPECT_EQ(std::memcmp(a.valuePtr(), b.valuePtr(), sizeof(double) * n), 0);
}

void shared_stages_same_bits(const VectorXd& a, const VectorXd& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())), 0);
}

/// CVODE BDF (KLU) from the loop's initial state to t = 1 s; the final state.
VectorXd shared_stages_final_state(const ClosedLoopSystem& system) {
  CvodeOptions o;
  o.rtol = 1e-8;
  o.atol = 1e-8;
  VectorXd last;
  make_cvode_integrator(system.A(), o)->integrate(system.initial_state(), {0.0, 0.5, 1.0},
                                                  [&](std::size_t, double, const Eigen::Ref<const VectorXd>& x) {
                                                    last = x;
                                                    return true;
                                                  });
  return last;
}

TEST(SharedStages, SharedLoopEqualsTheCopyingLoop) {
  const Scenario scenario = shared_stages_scenario();
  const GraphAnalysis graph = analyze_graph(scenario);
  const NetworkDesign design = design_network(scenario);
  for (Coordinates c : {Coordinates::physical, Coordinates::error}) {
    const ClosedLoopSystem copying(scenario, graph, design, c);
    const ClosedLoopSystem shared(std::make_shared<const Scenario>(scenario), std::make_shared<const GraphAnalysis>(graph),
                                  std::make_shared<const NetworkDesign>(design), c);
    shared_stages_same_csr(copying.A(), shared.A());
    shared_stages_same_csr(copying.physical_A(), shared.physical_A());
    shared_stages_same_csr(copying.physical_outputs().e, shared.physical_outputs().e);
    shared_stages_same_bits(copying.initial_state(), shared.initial_state());
    shared_stages_same_bits(copying.error_map().to_error(copying.initial_physical_state()),
                     shared.error_map().to_error(shared.initial_physical_state()));
    shared_stages_same_bits(shared_stages_final_state(copying), shared_stages_final_state(shared));
  }
}

TEST(SharedStages, TheLoopHoldsTheCallersObjectsNotCopies) {
  auto scenario = std::make_shared<const Scenario>(shared_stages_scenario());
  auto graph = std::make_shared<const GraphAnalysis>(analyze_graph(*scenario));
  auto design = std::make_shared<const NetworkDesign>(design_network(*scenario));
  const ClosedLoopSystem loop = assemble_loop(scenario, graph, design, Coordinates::physical);
  EXPECT_EQ(loop.scenario().get(), scenario.get());
  EXPECT_EQ(loop.graph().get(), graph.get());
  EXPECT_EQ(loop.design().get(), design.get());
  // The copying constructors make the loop's own copies.
  const ClosedLoopSystem copying(*scenario, *graph, *design, Coordinates::physical);
  EXPECT_NE(copying.design().get(), design.get());
  EXPECT_THROW(ClosedLoopSystem(nullptr, graph, design, Coordinates::physical), std::invalid_argument);
  EXPECT_THROW(assemble_loop(scenario, graph, nullptr, Coordinates::physical, Controller::feedforward),
               std::invalid_argument);
}

TEST(SharedStages, TheLoopOutlivesTheCallersObjects) {
  // Built from stages that are all gone before the loop is used: the lazy physical_A() (error
  // coordinates) and error_map() (physical coordinates) read them again afterwards. With
  // references instead of shared ownership this reads freed memory (the ASan tree reports it).
  std::optional<ClosedLoopSystem> error_loop, physical_loop, copied_loop;
  {
    auto scenario = std::make_shared<const Scenario>(shared_stages_scenario());
    auto graph = std::make_shared<const GraphAnalysis>(analyze_graph(*scenario));
    auto design = std::make_shared<const NetworkDesign>(design_network(*scenario));
    error_loop.emplace(scenario, graph, design, Coordinates::error);
    physical_loop.emplace(scenario, graph, design, Coordinates::physical);
    const Scenario local = *scenario;
    copied_loop.emplace(local, analyze_graph(local), design_network(local), Coordinates::physical);
  }
  const Scenario scenario = shared_stages_scenario();
  const ClosedLoopSystem reference(scenario, analyze_graph(scenario), design_network(scenario), Coordinates::physical);
  shared_stages_same_csr(error_loop->physical_A(), reference.A());
  const VectorXd x0 = reference.initial_physical_state();
  shared_stages_same_bits(physical_loop->error_map().to_error(x0), reference.error_map().to_error(x0));
  shared_stages_same_bits(copied_loop->error_map().to_error(x0), reference.error_map().to_error(x0));
  shared_stages_same_bits(error_loop->to_physical(error_loop->initial_state(), 0.5),
                   reference.error_map().to_physical(reference.error_map().to_error(x0), 0.5));
}

TEST(SharedStages, PreparedSimulationHoldsOneDesign) {
  auto scenario = std::make_shared<const Scenario>(shared_stages_scenario());
  SimulationOptions o;
  o.t_end = 1.0;
  o.method = SimulationMethod::bdf;
  o.rtol = o.atol = 1e-8;
  PreparedSimulation prepared = prepare_simulation(scenario, o);
  ASSERT_TRUE(prepared.certificate);
  EXPECT_EQ(prepared.system.design().get(), &prepared.certificate->design);
  EXPECT_EQ(prepared.system.graph().get(), &prepared.certificate->graph);
  EXPECT_EQ(prepared.system.scenario().get(), scenario.get());  // the caller's, no copy
  // The regulator solutions' matrices are released; the residuals the verdict reads stay.
  const NetworkCertificate full = certify_network(*scenario);
  ASSERT_EQ(prepared.certificate->drones.size(), full.drones.size());
  for (std::size_t i = 0; i < full.drones.size(); ++i) {
    const RegulatorSolution& r = prepared.certificate->drones[i].regulator;
    EXPECT_EQ(r.X.size() + r.Z.size() + r.Xa.size(), 0);
    EXPECT_GT(full.drones[i].regulator.Z.size(), 0);
    EXPECT_EQ(r.residual, full.drones[i].regulator.residual);
    EXPECT_EQ(r.output_residual, full.drones[i].regulator.output_residual);
    EXPECT_EQ(r.solvable, full.drones[i].regulator.solvable);
    const DroneCertificate& d = prepared.certificate->drones[i];
    EXPECT_TRUE(d.eigenvalues.empty() && d.eigenvalues_nominal.empty());
    EXPECT_EQ(d.abscissa, full.drones[i].abscissa);
    EXPECT_EQ(d.abscissa_nominal, full.drones[i].abscissa_nominal);
    EXPECT_EQ(d.placement_error, full.drones[i].placement_error);
  }
  EXPECT_EQ(prepared.certificate->nominal_failures(), full.nominal_failures());
  // The reference overload gives the same run (bit for bit), from its own copy of the scenario.
  MemorySink shared_sink, copied_sink;
  const PreparedSimulation copied = prepare_simulation(*scenario, o);
  EXPECT_NE(copied.system.scenario().get(), scenario.get());
  EXPECT_EQ(copied.system.design().get(), &copied.certificate->design);
  const Scenario& run = *scenario;
  const SimulationSummary a = simulate(run, prepared, o, shared_sink);
  const SimulationSummary b = simulate(run, copied, o, copied_sink);
  EXPECT_EQ(a.stats.steps, b.stats.steps);
  const Eigen::MatrixXd va = shared_sink.values(), vb = copied_sink.values();
  ASSERT_EQ(va.size(), vb.size());
  EXPECT_EQ(std::memcmp(va.data(), vb.data(), sizeof(double) * static_cast<std::size_t>(va.size())), 0);
  // With --tau the loop holds the lagged scenario (the file's is not changed).
  o.tau = 0.05;
  const PreparedSimulation lagged = prepare_simulation(scenario, o);
  EXPECT_NE(lagged.system.scenario().get(), scenario.get());
  EXPECT_THROW(prepare_simulation(std::shared_ptr<const Scenario>(), o), std::invalid_argument);
}

/// simulate's rows with `request` (the faces' one options builder) on the 30-drone lattice.
Eigen::MatrixXd klu_ordering_rows(const SimulateRequest& request, SimulationSummary* summary = nullptr) {
  GenerateOptions g;
  g.drones = 30;
  g.seers = 3;
  g.graph = GeneratedGraph::lattice;
  const Scenario scenario = generate_scenario(g);
  const SimulationOptions o = simulation_options(scenario, request);
  MemorySink sink;
  const SimulationSummary s = simulate(scenario, prepare_simulation(scenario, o), o, sink);
  if (summary) *summary = s;
  return sink.values();
}

SimulateRequest klu_ordering_request() {
  SimulateRequest r;
  r.t_end = 2.0;
  r.dt = 0.5;
  r.rtol = 1e-10;
  r.atol = 1e-10;
  r.method = "bdf";
  return r;
}

TEST(SimulateKluOrdering, DefaultIsTheOptionAbsentBitForBit) {
  SimulateRequest colamd = klu_ordering_request();
  colamd.klu_ordering = "colamd";
  const Eigen::MatrixXd absent = klu_ordering_rows(klu_ordering_request());
  const Eigen::MatrixXd given = klu_ordering_rows(colamd);
  ASSERT_EQ(absent.size(), given.size());
  EXPECT_EQ(std::memcmp(absent.data(), given.data(), sizeof(double) * static_cast<std::size_t>(absent.size())), 0);
  EXPECT_EQ(SimulationOptions{}.klu_ordering, KluOrdering::colamd);
}

TEST(SimulateKluOrdering, AmdAgreesWithColamdToTheTolerance) {
  SimulateRequest amd = klu_ordering_request();
  amd.klu_ordering = "amd";
  const Eigen::MatrixXd colamd_rows = klu_ordering_rows(klu_ordering_request());
  const Eigen::MatrixXd amd_rows = klu_ordering_rows(amd);
  ASSERT_EQ(colamd_rows.rows(), amd_rows.rows());
  ASSERT_EQ(colamd_rows.cols(), amd_rows.cols());
  // Both runs meet rtol = atol = 1e-10 per step and differ only by the solves' rounding (other
  // pivots): the outputs (positions ~1e2-1e3 m) agree far below their size; 1e-6 relative
  // leaves room for the accumulated local errors of the ~1e3 steps (as tests/klu_ordering_test).
  const double scale = colamd_rows.cwiseAbs().maxCoeff();
  EXPECT_LE((colamd_rows - amd_rows).cwiseAbs().maxCoeff(), 1e-6 * scale);
}

TEST(SimulateKluOrdering, RefusedWhereKluFactorsNothing) {
  const Scenario scenario = paper_scenario();
  SimulateRequest r;
  r.klu_ordering = "amd";
  r.linear_solver = "gmres";
  EXPECT_THROW(simulation_options(scenario, r), UsageError);
  r.linear_solver = "klu";
  r.method = "expm";
  EXPECT_THROW(simulation_options(scenario, r), UsageError);
  r.method = "bdf";
  EXPECT_EQ(simulation_options(scenario, r).klu_ordering, KluOrdering::amd);
  r.klu_ordering = "metis";
  EXPECT_THROW(simulation_options(scenario, r), UsageError);
  const test::CommandResult cli = test::run_cli("simulate --klu-ordering amd --linear-solver gmres --t-end 0.1");
  test::expect_one_error_line(cli, 2, "--klu-ordering amd");
}

}  // namespace
}  // namespace formpursuit
