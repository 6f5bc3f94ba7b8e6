// formpursuit._core: the Python face of the library (docs/python.md), beside the CLI face of
// src/cli/. Like a CLI command, each function here is options -> one library call -> result:
// it converts Python arguments into the library's options structs (the CLI's defaults), runs
// the library with the GIL released and SIGINT turned into a cancellation flag, and hands the
// numbers back as NumPy arrays without copies. The pure-Python layer (python/formpursuit/)
// adds the docstrings, result classes, __repr__ and to_pandas().

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdlib>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "formpursuit/batch/launcher.hpp"
#include "formpursuit/batch/montecarlo.hpp"
#include "formpursuit/batch/sweep.hpp"
#include "formpursuit/model/input_limit.hpp"
#include "formpursuit/model/switch_seed.hpp"
#include "formpursuit/core/enum_names.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/interrupt.hpp"
#include "formpursuit/core/output_file.hpp"
#include "formpursuit/core/parallel.hpp"
#include "formpursuit/io/report.hpp"
#include "formpursuit/io/robust_report.hpp"
#include "formpursuit/io/system_export.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/model/ranges.hpp"
#include "formpursuit/model/scenario.hpp"
#include "formpursuit/run/analysis.hpp"
#include "formpursuit/run/output_sink.hpp"
#include "formpursuit/run/robust.hpp"
#include "formpursuit/run/simulate_request.hpp"
#include "formpursuit/run/simulation.hpp"

namespace py = pybind11;

namespace formpursuit::python {
namespace {

// ---------------------------------------------------------------------------------------
// Errors: the library's exception classes become formpursuit.errors' (ScenarioError with .path)

void raise_python(const char* name, const std::string& message, const std::string* path = nullptr) {
  const py::object cls = py::module_::import("formpursuit.errors").attr(name);
  const py::object exc = path ? cls(message, *path) : cls(message);
  PyErr_SetObject(cls.ptr(), exc.ptr());
}

void translate_exception(std::exception_ptr p) {
  try {
    if (p) std::rethrow_exception(p);
  } catch (const ScenarioError& e) {
    raise_python("ScenarioError", e.what(), &e.path());
  } catch (const UsageError& e) {
    raise_python("UsageError", e.what());
  } catch (const DesignError& e) {
    raise_python("DesignError", e.what());
  } catch (const NumericalError& e) {
    raise_python("NumericalError", e.what());
  }
}

// ---------------------------------------------------------------------------------------
// Ctrl-C: while a long call runs with the GIL released, Python's own SIGINT handler cannot run
// Python code, so the library's InterruptGuard (core/interrupt) takes SIGINT for the call's
// duration and the library polls its flag (at every output time, between batch chunks); the
// call then stops and raises KeyboardInterrupt, and the guard gives SIGINT back to Python.
// Signal handlers belong to the main thread: a call from another Python thread runs without a
// guard (uncancellable, as Python's own signal handling is there).

class Cancellation {
 public:
  Cancellation() {
    const py::object threading = py::module_::import("threading");
    if (threading.attr("current_thread")().is(threading.attr("main_thread")())) guard_.emplace();
  }
  /// The predicate for the library's options; empty without a guard.
  std::function<bool()> predicate() const {
    if (!guard_) return {};
    const InterruptGuard* g = &*guard_;
    return [g] { return g->cancelled(); };
  }
  bool cancelled() const { return guard_ && guard_->cancelled(); }
  /// With the GIL held.
  void raise_if_cancelled() const {
    if (!cancelled()) return;
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }

 private:
  std::optional<InterruptGuard> guard_;
};

// ---------------------------------------------------------------------------------------
// Arrays without copies: a vector moved to the heap, owned by the array through a capsule.

py::array_t<double> to_array(std::vector<double>&& values, std::vector<py::ssize_t> shape) {
  auto* heap = new std::vector<double>(std::move(values));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>(std::move(shape), heap->data(), owner);
}

/// Splits one CSV line at commas (the library's rows have no quoting).
std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  for (std::string f; std::getline(in, f, ',');) fields.push_back(f);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

/// Appends the numbers of CSV rows (shortest round-trip, inf, nan, integers: strtod reads each back
/// exactly) to `values`; returns the rows read. Lines before `skip` (a header) are skipped.
std::size_t parse_rows(const std::string& text, std::size_t columns, std::vector<double>& values, std::size_t skip = 0) {
  std::size_t rows = 0, line_no = 0;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line); ++line_no) {
    if (line_no < skip || line.empty()) continue;
    const std::vector<std::string> fields = split_fields(line);
    if (fields.size() != columns)
      throw std::runtime_error("internal: a row of " + std::to_string(fields.size()) + " fields, expected " +
                               std::to_string(columns));
    for (const std::string& f : fields) values.push_back(std::strtod(f.c_str(), nullptr));
    ++rows;
  }
  return rows;
}

/// `columns` and `values` (rows x columns) of a CSV text with its header line.
py::tuple csv_table(const std::string& text) {
  const std::string header = text.substr(0, text.find('\n'));
  const std::vector<std::string> columns = split_fields(header);
  std::vector<double> values;
  const std::size_t rows = parse_rows(text, columns.size(), values, 1);
  return py::make_tuple(columns, to_array(std::move(values), {static_cast<py::ssize_t>(rows),
                                                              static_cast<py::ssize_t>(columns.size())}));
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

template <class E>
E enum_option(const std::string& value, const char* option) {
  const auto parsed = parse_enum<E>(value);
  if (!parsed)
    throw UsageError(std::string(option) + ": expected one of " + enum_choices<E>(", ") + ", got '" + value + "'");
  return *parsed;
}

// ---------------------------------------------------------------------------------------
// Scenario

/// A parsed scenario with its text: what `Scenario` of the Python layer wraps. Immutable; an
/// edit in Python builds a new one from edited JSON (validated again by the library).
struct ScenarioHandle {
  std::shared_ptr<const Scenario> scenario;
  std::string text;    ///< the text it was parsed from (comments and all)
  std::string source;  ///< the name given to parse_scenario (messages, the default name)
};

ScenarioHandle parse_handle(std::string text, const std::string& source) {
  ScenarioHandle h;
  h.scenario = std::make_shared<const Scenario>(parse_scenario(text, source));
  h.text = std::move(text);
  h.source = source;
  return h;
}

/// The scenario text as comment-free JSON; nlohmann writes every double in a form that reads
/// back to the same double, so the JSON parses to the same scenario.
std::string handle_json(const ScenarioHandle& h, int indent) {
  return nlohmann::json::parse(h.text, nullptr, true, /*ignore_comments=*/true).dump(indent);
}

// ---------------------------------------------------------------------------------------
// simulate

/// The rows in memory, row-major (t separately), optionally also written to a CSV file.
class ArraySink final : public OutputSink {
 public:
  explicit ArraySink(std::string csv_path) {
    if (!csv_path.empty()) csv_.emplace(std::move(csv_path));
  }
  void begin(const Scenario& scenario, const std::vector<std::size_t>& drones) override {
    drones_ = drones;
    columns = output_columns(scenario, drones);
    for (std::size_t i : drones) ids.push_back(scenario.drones[i].id);
    if (csv_) csv_->begin(scenario, drones);
  }
  void row(double t, const Outputs& outputs) override {
    times.push_back(t);
    for_each_output_value(outputs, drones_, [this](double v) { values.push_back(v); });
    if (csv_) csv_->row(t, outputs);
  }
  void end(bool complete) override {
    if (csv_) csv_->end(complete);
  }
  const CsvSink* csv() const { return csv_ ? &*csv_ : nullptr; }

  std::vector<std::string> columns;
  std::vector<int> ids;
  std::vector<double> times;
  std::vector<double> values;

 private:
  std::vector<std::size_t> drones_;
  std::optional<CsvSink> csv_;
};

/// One field of every drone, in id order.
template <class Field>
auto per_drone(const ScenarioHandle& h, Field field) {
  std::vector<decltype(field(h.scenario->drones.front()))> values;
  for (const Drone& d : h.scenario->drones) values.push_back(field(d));
  return values;
}

py::object optional_double(const std::optional<double>& v) { return v ? py::object(py::float_(*v)) : py::none(); }

py::list vector3(const Eigen::Vector3d& v) { return py::cast(std::vector<double>{v(0), v(1), v(2)}); }

py::dict summary_dict(const SimulationSummary& s) {
  py::dict d;
  d["scenario"] = s.scenario;
  d["drones"] = s.drones;
  d["seers"] = s.seers;
  d["state_dim"] = static_cast<long long>(s.state_dim);
  d["coords"] = std::string(enum_name(s.coords));
  d["controller"] = std::string(enum_name(s.controller));
  d["sample_period"] = optional_double(s.sample_period);
  d["sampled_spectral_radius"] = optional_double(s.sampled_spectral_radius);
  d["integrator"] = s.integrator;
  d["rtol"] = s.rtol;
  d["atol"] = s.atol;
  d["dt"] = s.dt;
  d["t_end"] = s.t_end;
  d["outputs"] = s.outputs;
  d["t_reached"] = s.t_reached;
  d["initial_error"] = s.initial_error;
  d["peak_error"] = s.peak_error;
  d["peak_time"] = s.peak_time;
  d["final_error"] = s.final_error;
  d["settling_time"] = s.settling_time;
  d["peak_u"] = s.peak_u;
  d["input_limits"] = s.input_limits;  // [] without a finite limit (model.md section 12)
  d["anti_windup"] = std::string(enum_name(s.anti_windup));
  d["last_saturation_time"] = optional_double(s.last_saturation_time);
  d["lags"] = s.lags;  // [] without an inner-loop lag (model.md section 12)
  d["converged"] = s.metrics.converged;
  d["rms_error"] = s.metrics.rms_error;
  d["saturated_fraction"] = s.metrics.saturated_fraction;
  d["ids"] = s.ids;
  py::list bias;
  for (const Eigen::Vector3d& b : s.bias_found) bias.append(vector3(b));
  d["bias_found"] = bias;
  d["bias_predicted"] = vector3(s.bias_predicted);
  d["bias_deviation"] = s.bias_deviation;
  d["network_abscissa"] = s.network_abscissa;
  d["unstable"] = s.unstable;
  d["diverged"] = s.diverged;
  d["integrator_failure"] = s.integrator_failure;
  d["certified"] = s.certified;
  d["nominal_failures"] = s.nominal_failures;
  py::dict st;
  st["steps"] = s.stats.steps;
  st["rhs_evals"] = s.stats.rhs_evals;
  st["linear_setups"] = s.stats.linear_setups;
  st["linsys_evals"] = s.stats.linsys_evals;
  st["nonlinear_iterations"] = s.stats.nonlinear_iterations;
  st["nonlinear_failures"] = s.stats.nonlinear_failures;
  st["error_test_failures"] = s.stats.error_test_failures;
  st["expm_evaluations"] = s.stats.expm_evaluations;
  st["restarts"] = s.stats.restarts;
  st["linear_iterations"] = s.stats.linear_iterations;
  st["linear_failures"] = s.stats.linear_failures;
  st["last_order"] = s.stats.last_order;
  st["last_step"] = s.stats.last_step;
  d["stats"] = st;
  d["wall_seconds"] = s.wall_seconds;
  d["integration_seconds"] = s.integration_seconds;
  if (s.verification) {
    py::dict v;
    v["relative_error"] = s.verification->relative_error;
    v["reference_max_norm"] = s.verification->reference_max_norm;
    v["max_abs_e_vs_exact"] = s.verification->max_abs_e_vs_exact;
    v["max_abs_e_vs_physical_run"] = optional_double(s.verification->max_abs_e_vs_physical_run);
    v["relative_error_vs_physical_run"] = optional_double(s.verification->relative_error_vs_physical_run);
    d["verification"] = v;
  } else {
    d["verification"] = py::none();
  }
  d["csv_path"] = s.csv_path.empty() ? py::object(py::none()) : py::object(py::str(s.csv_path));
  d["csv_drones"] = s.csv_drones;
  return d;
}

py::dict run_simulate(const ScenarioHandle& h, std::optional<double> t_end, std::optional<double> dt,
                      std::optional<double> rtol, std::optional<double> atol, const std::string& method,
                      const std::string& linear_solver, const std::string& controller,
                      std::optional<double> sample_period, const std::string& coords, bool verify,
                      std::optional<std::vector<int>> drones_out, const std::string& out,
                      std::optional<std::string> export_dir, unsigned threads, bool force,
                      std::optional<double> loss, std::optional<std::string> loss_policy,
                      std::optional<long> delay_samples, std::optional<std::uint64_t> link_seed,
                      std::optional<double> noise_p, std::optional<double> noise_v,
                      std::optional<std::uint64_t> noise_seed, std::optional<double> u_max,
                      std::optional<std::string> anti_windup, std::optional<std::uint64_t> switch_seed,
                      std::optional<double> tau, const std::string& klu_ordering) {
  // switch_seed overrides switching.random.seed, as the CLI's --switch-seed (model/switch_seed.hpp).
  // The loop shares the handle's scenario (no copy), as the CLI's.
  const std::shared_ptr<const Scenario> shared =
      switch_seed ? std::make_shared<const Scenario>(with_switch_seed(*h.scenario, *switch_seed, "switch_seed")) : h.scenario;
  const Scenario& scenario = *shared;
  // The library's one options builder (run/simulate_request.hpp), as the CLI's make_options.
  SimulateRequest request;
  request.t_end = t_end;
  request.dt = dt;
  request.rtol = rtol;
  request.atol = atol;
  request.method = method;
  request.linear_solver = linear_solver;
  request.klu_ordering = klu_ordering;
  request.coords = coords;
  request.controller = controller;
  request.verify = verify;
  request.drones_out = std::move(drones_out);
  request.out = out;
  request.sample_period = sample_period;
  request.export_system = export_dir.has_value();
  request.threads = threads;
  request.force = force;
  request.loss = loss;
  request.loss_policy = loss_policy;
  request.delay_samples = delay_samples;
  request.link_seed = link_seed;
  request.noise_p = noise_p;
  request.noise_v = noise_v;
  request.noise_seed = noise_seed;
  request.u_max = u_max;  // the CLI's --u-max: the same range table (inf: off)
  request.anti_windup = anti_windup;
  request.tau = tau;  // the CLI's --tau: the same range table (0: off)
  SimulationOptions o = simulation_options(scenario, request, OptionSpelling::python);

  const Cancellation cancel;
  o.cancelled = cancel.predicate();
  ArraySink sink(out);
  SimulationSummary summary;
  std::optional<ExportInfo> info;
  {
    const py::gil_scoped_release release;
    std::optional<std::filesystem::path> dir;
    if (export_dir) dir = prepare_export_dir(*export_dir);
    const PreparedSimulation prepared = prepare_simulation(shared, o);
    summary = simulate(scenario, prepared, o, sink);
    if (!summary.interrupted && dir) info = export_system(scenario, prepared.system, o, *dir);
  }
  cancel.raise_if_cancelled();
  if (const CsvSink* csv = sink.csv(); csv && csv->committed()) {
    summary.csv_path = csv->path();
    summary.csv_drones = csv->drones();
  }
  std::ostringstream text;
  print_summary(text, summary);
  py::dict r;
  const auto n = static_cast<py::ssize_t>(sink.times.size());
  const auto columns = static_cast<py::ssize_t>(sink.columns.size());
  r["t"] = to_array(std::move(sink.times), {n});
  r["values"] = to_array(std::move(sink.values), {n, columns});
  r["columns"] = sink.columns;
  r["ids"] = sink.ids;
  r["summary"] = summary_dict(summary);
  r["summary_text"] = text.str();
  if (info) {
    py::dict e;
    e["dir"] = *export_dir;
    e["dim"] = static_cast<long long>(info->dim);
    e["nonzeros"] = static_cast<long long>(info->nonzeros);
    e["outputs"] = info->outputs;
    e["reference"] = info->reference;
    r["export"] = e;
  } else {
    r["export"] = py::none();
  }
  return r;
}

// ---------------------------------------------------------------------------------------
// analyze, robust

py::tuple run_analyze(const ScenarioHandle& h, std::optional<double> sample_period, unsigned threads) {
  AnalysisOptions request;
  // The CLI's: the file's simulation.sample_period unless the caller gives one.
  request.sample_period = sample_period ? sample_period : h.scenario->simulation.sample_period;
  request.threads = threads;
  std::string json, text;
  {
    const py::gil_scoped_release release;
    const Analysis analysis = analyze(*h.scenario, request);
    json = report_json(*h.scenario, analysis).dump(2) + "\n";
    std::ostringstream out;
    write_report_text(out, *h.scenario, analysis);
    text = out.str();
  }
  return py::make_tuple(json, text);
}

/// `robust`'s result: the analysis, kept for the curve (computed on demand, like --curve).
struct RobustHandle {
  std::shared_ptr<const Scenario> scenario;
  std::shared_ptr<const RobustAnalysis> analysis;
};

RobustHandle run_robust(const ScenarioHandle& h, double w_min, double w_max) {
  RobustnessOptions options;
  options.w_min = w_min;
  options.w_max = w_max;
  const py::gil_scoped_release release;
  return {h.scenario, std::make_shared<const RobustAnalysis>(robust_analysis(*h.scenario, options))};
}

// ---------------------------------------------------------------------------------------
// sweep, montecarlo

py::dict run_sweep_points(const ScenarioHandle& h, const std::string& param, double from, double to, int count,
                          bool simulate_points, const std::string& out, bool resume, bool force,
                          std::vector<double> given_values, std::optional<std::string> anti_windup) {
  require_resume_target(resume, out);
  // anti_windup overrides limits.anti_windup for the runs, as the CLI's --anti-windup (model/input_limit.hpp).
  const Scenario scenario =
      anti_windup ? with_anti_windup(*h.scenario, *anti_windup, simulate_points, "anti_windup") : *h.scenario;
  const Cancellation cancel;
  std::vector<double> values;
  std::string header;
  SweepRun run;
  int rank = 0, size = 1;
  {
    const py::gil_scoped_release release;
    SweepSpec spec;
    spec.param = param;
    spec.from = from;
    spec.to = to;
    spec.count = count;
    spec.simulate = simulate_points;
    spec.force = force;
    spec.values = std::move(given_values);
    const SweepEvaluator ev(scenario, spec);
    header = ev.header();
    // Under an MPI launcher (mpirun -n P python3 script.py) the points are split across the
    // ranks as by the CLI; rank 0 gets every row, the other ranks none (root false).
    run_with_ranks([&](ChunkTransport* ranks) {
      SweepRunOptions o;
      o.out = out;
      o.resume = resume;
      if (!ranks) o.cancelled = cancel.predicate();  // under a launcher, Ctrl-C is the launcher's
      o.transport = ranks;
      o.on_point = [&](const SweepPoint& p) {
        const std::vector<double> row = ev.numbers(p);
        values.insert(values.end(), row.begin(), row.end());
      };
      run = run_sweep(ev, o);
      rank = ranks ? ranks->rank() : 0;
      size = ranks ? ranks->size() : 1;
      return 0;
    });
  }
  cancel.raise_if_cancelled();
  header.pop_back();  // the newline
  const std::vector<std::string> columns = split_fields(header);
  const auto rows = static_cast<py::ssize_t>(values.size() / columns.size());
  py::dict r;
  r["columns"] = columns;
  r["values"] = to_array(std::move(values), {rows, static_cast<py::ssize_t>(columns.size())});
  r["stable_points"] = run.stable_points;
  r["complete"] = run.complete;
  r["largest_stable_period"] = optional_double(run.largest_stable_period);
  r["resumed"] = run.batch.resumed;
  r["computed"] = run.batch.computed;
  r["root"] = run.batch.root;
  r["rank"] = rank;
  r["ranks"] = size;
  return r;
}

py::dict run_montecarlo_samples(const ScenarioHandle& h, std::uint64_t samples, std::uint64_t seed,
                                const std::string& w_dist, const std::string& mu_eta_dist,
                                const std::string& mu_theta_dist, unsigned threads, bool simulate_samples,
                                const std::string& out, bool resume, bool force, const std::string& loss_dist,
                                bool vary_seeds, const std::string& tau_dist, const std::string& u_max_dist,
                                std::optional<std::string> anti_windup) {
  // The CLI's order of checks (src/cli/montecarlo_command.cpp): counts and distributions
  // before the scenario's design.
  check_sample_count(samples);
  require_resume_target(resume, out);
  MonteCarloSpec spec;
  spec.seed = seed;
  spec.w = Distribution::parse(w_dist, "w_dist");
  spec.mu_eta = Distribution::parse(mu_eta_dist, "mu_eta_dist");
  spec.mu_theta = Distribution::parse(mu_theta_dist, "mu_theta_dist");
  spec.simulate = simulate_samples;
  spec.force = force;
  spec.loss = Distribution::parse(loss_dist, "loss_dist");
  spec.vary_seeds = vary_seeds;
  spec.tau = Distribution::parse(tau_dist, "tau_dist");
  spec.u_max = Distribution::parse(u_max_dist, "u_max_dist");
  const Scenario scenario =
      anti_windup ? with_anti_windup(*h.scenario, *anti_windup, simulate_samples, "anti_windup") : *h.scenario;
  const Cancellation cancel;
  std::string header, rows_text;
  std::vector<double> values;
  MonteCarloRun run;
  std::optional<SampleParameters> worst;
  std::optional<RmsPerSigma> per_sigma;  // rms_error per unit noise.sigma_p (needs the evaluator's scenario)
  unsigned used_threads = 0;
  int rank = 0, size = 1;
  {
    const py::gil_scoped_release release;
    const MonteCarloEvaluator ev(scenario, spec);
    header = ev.header();
    // Under an MPI launcher (mpirun -n P python3 script.py) the samples are split across the
    // ranks as by the CLI (1 thread per rank unless threads); rank 0 gets every row.
    run_with_ranks([&](ChunkTransport* ranks) {
      MonteCarloRunOptions o;
      o.samples = samples;
      o.threads = used_threads = threads ? threads : ranks ? 1 : worker_count(0);
      o.out = out;
      o.resume = resume;
      if (!ranks) o.cancelled = cancel.predicate();  // under a launcher, Ctrl-C is the launcher's
      o.transport = ranks;
      o.on_chunk = [&](const Chunk& c) { parse_rows(c.text, ev.columns(), values); };
      run = run_montecarlo(ev, o);
      rank = ranks ? ranks->rank() : 0;
      size = ranks ? ranks->size() : 1;
      if (run.complete && run.batch.resumed > 0) {  // the resumed rows are the file's
        values.clear();
        parse_rows(read_text_file(out), ev.columns(), values, 1);
      }
      if (run.complete && run.summary.worst) worst = ev.parameters(*run.summary.worst);
      if (run.complete) per_sigma = rms_per_sigma(run.summary, ev.model().scenario);
      return 0;
    });
  }
  cancel.raise_if_cancelled();
  header.pop_back();
  const std::vector<std::string> columns = split_fields(header);
  const auto rows = static_cast<py::ssize_t>(values.size() / columns.size());
  const MonteCarloSummary& s = run.summary;
  py::dict summary;
  summary["samples"] = s.samples;
  summary["stable"] = s.stable;
  summary["p_stable"] = s.p_stable;
  summary["wilson_interval"] = py::make_tuple(s.interval.lo, s.interval.hi);
  // With simulate: P(converged) of the runs and its Wilson interval; None without.
  summary["runs"] = s.runs;
  summary["converged"] = s.runs ? py::object(py::int_(s.converged)) : py::none();
  summary["p_converged"] = s.runs ? py::object(py::float_(s.p_converged)) : py::none();
  summary["converged_wilson_interval"] =
      s.runs ? py::object(py::make_tuple(s.converged_interval.lo, s.converged_interval.hi)) : py::none();
  // With simulate: the runs' rms_error mean, sd and the 95 % interval of the mean (None below
  // 2 runs), and per unit noise.sigma_p where the loop is linear in its noise.
  const bool rms = s.rms_runs >= 2;
  summary["rms_error_mean"] = rms ? py::object(py::float_(s.rms_mean)) : py::none();
  summary["rms_error_diverged"] = s.rms_infinite;
  summary["rms_error_sd"] = rms ? py::object(py::float_(s.rms_sd)) : py::none();
  summary["rms_error_interval"] = rms ? py::object(py::make_tuple(s.rms_ci_lo, s.rms_ci_hi)) : py::none();
  summary["rms_error_per_sigma_p"] = rms && per_sigma ? py::object(py::float_(per_sigma->per_sigma)) : py::none();
  summary["margin_q05"] = s.margin_q05;
  summary["margin_q50"] = s.margin_q50;
  summary["margin_q95"] = s.margin_q95;
  summary["nan_samples"] = s.nan_samples;
  summary["worst"] = s.worst ? py::object(py::int_(*s.worst)) : py::none();
  summary["worst_abscissa"] = s.worst ? py::object(py::float_(s.worst_abscissa)) : py::none();
  if (worst) {
    py::dict p;
    p["w"] = worst->w;
    p["mu_eta"] = worst->mu_eta;
    p["mu_theta"] = worst->mu_theta;
    summary["worst_parameters"] = p;
  } else {
    summary["worst_parameters"] = py::none();
  }
  summary["threads"] = used_threads;
  summary["resumed"] = run.batch.resumed;
  summary["computed"] = run.batch.computed;
  summary["ranks"] = size;
  py::dict r;
  r["columns"] = columns;
  r["values"] = to_array(std::move(values), {rows, static_cast<py::ssize_t>(columns.size())});
  r["summary"] = run.batch.root ? py::object(summary) : py::object(py::none());  // other ranks hold no rows
  r["complete"] = run.complete;
  r["root"] = run.batch.root;
  r["rank"] = rank;
  r["ranks"] = size;
  return r;
}

}  // namespace
}  // namespace formpursuit::python

PYBIND11_MODULE(_core, m) {
  using namespace formpursuit;
  using namespace formpursuit::python;
  m.doc() = "formpursuit._core: the C++ library's entry points (use the formpursuit package, not this module).";
  py::register_exception_translator(translate_exception);

  py::class_<ScenarioHandle>(m, "ScenarioHandle", "A parsed, validated scenario (wrapped by formpursuit.Scenario).")
      .def_property_readonly("text", [](const ScenarioHandle& h) { return h.text; })
      .def_property_readonly("source", [](const ScenarioHandle& h) { return h.source; })
      .def_property_readonly("name", [](const ScenarioHandle& h) { return h.scenario->name; })
      .def_property_readonly("ids", [](const ScenarioHandle& h) { return per_drone(h, [](const Drone& d) { return d.id; }); })
      .def_property_readonly("seers",
                             [](const ScenarioHandle& h) {
                               std::vector<int> ids;
                               for (const Drone& d : h.scenario->drones)
                                 if (d.sees_target) ids.push_back(d.id);
                               return ids;
                             })
      .def_property_readonly("w", [](const ScenarioHandle& h) { return per_drone(h, [](const Drone& d) { return d.w; }); })
      .def_property_readonly("k_nominal",
                             [](const ScenarioHandle& h) { return per_drone(h, [](const Drone& d) { return d.k_nominal; }); })
      .def_property_readonly("mu_eta", [](const ScenarioHandle& h) { return h.scenario->gains.mu_eta; })
      .def_property_readonly("mu_theta", [](const ScenarioHandle& h) { return h.scenario->gains.mu_theta; })
      .def_property_readonly("edges",
                             [](const ScenarioHandle& h) {
                               std::vector<std::tuple<int, int, double>> edges;
                               for (const Edge& e : h.scenario->edges) edges.emplace_back(e.from, e.to, e.weight);
                               return edges;
                             })
      .def_property_readonly("simulation",
                             [](const ScenarioHandle& h) {
                               const SimulationSettings& s = h.scenario->simulation;
                               py::dict d;
                               d["t_end"] = s.t_end;
                               d["dt"] = s.dt;
                               d["rtol"] = s.rtol;
                               d["atol"] = s.atol;
                               return d;
                             })
      .def("json", &handle_json, py::arg("indent"));

  m.def("parse", [](std::string text, const std::string& source) { return parse_handle(std::move(text), source); },
        py::arg("text"), py::arg("source"));
  m.def("load", [](const std::string& path) {
    const Scenario parsed = load_scenario(path);  // the library's messages for unreadable files
    ScenarioHandle h;
    h.scenario = std::make_shared<const Scenario>(parsed);
    h.text = read_text_file(path);
    h.source = path;
    return h;
  }, py::arg("path"));
  m.def("paper", [] { return parse_handle(std::string(embedded_paper_scenario()), "paper-sec4"); });
  m.def("generate",
        [](int drones, int seers, std::uint64_t seed, const std::string& graph, bool undirected) {
          GenerateOptions o;
          o.drones = drones;
          o.seers = seers;
          o.seed = seed;
          o.graph = enum_option<GeneratedGraph>(graph, "graph");
          o.undirected = undirected;
          std::string text;
          {
            const py::gil_scoped_release release;
            text = generate_scenario_text(o);
          }
          return parse_handle(std::move(text), "generated scenario");
        },
        py::arg("drones"), py::arg("seers"), py::arg("seed"), py::arg("graph"), py::arg("undirected"));
  m.def("write_file", [](const std::string& path, const std::string& text) { write_file_atomically(path, text); },
        py::arg("path"), py::arg("text"));
  m.def("csv_table", [](const std::string& text) { return csv_table(text); }, py::arg("text"));

  m.def("analyze", &run_analyze, py::arg("scenario"), py::arg("sample_period"), py::arg("threads"));
  m.def("simulate", &run_simulate, py::arg("scenario"), py::arg("t_end"), py::arg("dt"), py::arg("rtol"),
        py::arg("atol"), py::arg("method"), py::arg("linear_solver"), py::arg("controller"), py::arg("sample_period"),
        py::arg("coords"), py::arg("verify"), py::arg("drones_out"), py::arg("out"), py::arg("export_dir"),
        py::arg("threads"), py::arg("force"), py::arg("loss"), py::arg("loss_policy"), py::arg("delay_samples"),
        py::arg("link_seed"), py::arg("noise_p"), py::arg("noise_v"), py::arg("noise_seed"), py::arg("u_max"),
        py::arg("anti_windup"), py::arg("switch_seed"), py::arg("tau"), py::arg("klu_ordering"));

  py::class_<RobustHandle>(m, "RobustHandle", "robust's analysis (wrapped by formpursuit.Robust).")
      .def("text",
           [](const RobustHandle& r) {
             std::ostringstream out;
             write_robust_text(out, *r.scenario, *r.analysis);
             return out.str();
           })
      .def("intervals_csv", [](const RobustHandle& r) { return robust_intervals_csv(*r.scenario, *r.analysis); })
      .def("curve_csv",
           [](const RobustHandle& r, long long points) {
             const py::gil_scoped_release release;
             return abscissa_curve_csv(*r.scenario, *r.analysis, points);
           },
           py::arg("points"));
  m.def("robust", &run_robust, py::arg("scenario"), py::arg("w_min"), py::arg("w_max"));
  m.def("check_curve_points", &check_curve_points, py::arg("points"));
  m.def("sweep", &run_sweep_points, py::arg("scenario"), py::arg("param"), py::arg("start"), py::arg("stop"),
        py::arg("count"), py::arg("simulate"), py::arg("out"), py::arg("resume"), py::arg("force"),
        py::arg("values"), py::arg("anti_windup"));
  m.def("montecarlo", &run_montecarlo_samples, py::arg("scenario"), py::arg("samples"), py::arg("seed"),
        py::arg("w_dist"), py::arg("mu_eta_dist"), py::arg("mu_theta_dist"), py::arg("threads"), py::arg("simulate"),
        py::arg("out"), py::arg("resume"), py::arg("force"), py::arg("loss_dist"), py::arg("vary_seeds"), py::arg("tau_dist"),
        py::arg("u_max_dist"), py::arg("anti_windup"));
}
