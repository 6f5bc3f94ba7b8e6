#include "formpursuit/run/simulate_request.hpp"

#include "formpursuit/core/enum_names.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/ranges.hpp"
#include "formpursuit/model/unreliable.hpp"

namespace formpursuit {
namespace {

/// "--linear-solver" or "linear_solver" for the option whose Python name is `python_name`.
std::string option_name(const std::string& python_name, OptionSpelling spelling) {
  if (spelling == OptionSpelling::python) return python_name;
  std::string flag = "--" + python_name;
  for (char& c : flag)
    if (c == '_') c = '-';
  return flag;
}

/// "--method expm" or "method='expm'".
std::string option_value(const std::string& python_name, const std::string& value, OptionSpelling spelling) {
  return spelling == OptionSpelling::python ? python_name + "='" + value + "'" : option_name(python_name, spelling) + " " + value;
}

template <class E>
E choice(const std::string& value, const std::string& python_name, OptionSpelling spelling) {
  const auto parsed = parse_enum<E>(value);
  if (!parsed)
    throw UsageError(option_name(python_name, spelling) + ": expected one of " + enum_choices<E>(", ") + ", got '" + value + "'");
  return *parsed;
}

/// The range table's check of an override (the CLI's own checks give the same bounds first).
void check_range(const std::string& python_name, const RealRange& range, const std::optional<double>& v,
                 OptionSpelling spelling) {
  if (v)
    if (const auto why = range_violation(range, *v)) throw UsageError(option_name(python_name, spelling) + ": " + *why);
}

/// The file's `links` and `noise` blocks with the request's overrides merged over them.
void apply_unreliable(const Scenario& scenario, const SimulateRequest& r, OptionSpelling spelling, SimulationOptions& o) {
  check_range("loss", ranges::loss, r.loss, spelling);
  check_range("noise_p", ranges::sigma_p, r.noise_p, spelling);
  check_range("noise_v", ranges::sigma_v, r.noise_v, spelling);
  if (r.delay_samples && (*r.delay_samples < 0 || static_cast<std::uint64_t>(*r.delay_samples) > ranges::delay_samples.hi))
    throw UsageError(option_name("delay_samples", spelling) + ": expected a whole number 0 .. " +
                     std::to_string(ranges::delay_samples.hi) + ", got " + std::to_string(*r.delay_samples));
  LinkOverrides links;
  links.loss = r.loss;
  if (r.loss_policy) links.policy = choice<LossPolicy>(*r.loss_policy, "loss_policy", spelling);
  links.delay_samples = r.delay_samples;
  links.seed = r.link_seed;
  if (links.any()) o.links = merge_links(scenario.links, links);
  NoiseOverrides noise;
  noise.sigma_p = r.noise_p;
  noise.sigma_v = r.noise_v;
  noise.seed = r.noise_seed;
  if (noise.any()) o.noise = merge_noise(scenario.noise, noise);
}

}  // namespace

SimulationOptions simulation_options(const Scenario& scenario, const SimulateRequest& r, OptionSpelling spelling) {
  SimulationOptions o = SimulationOptions::from_settings(scenario.simulation);
  if (r.t_end) o.t_end = *r.t_end;
  if (r.dt) o.dt = *r.dt;
  if (r.rtol) o.rtol = *r.rtol;
  if (r.atol) o.atol = *r.atol;
  o.method = choice<SimulationMethod>(r.method, "method", spelling);
  o.linear_solver = choice<LinearSolverKind>(r.linear_solver, "linear_solver", spelling);
  if (o.linear_solver == LinearSolverKind::gmres && o.method == SimulationMethod::expm)
    throw UsageError(option_value("linear_solver", "gmres", spelling) + " is CVODE's; " +
                     option_value("method", "expm", spelling) + " has no linear solver (use bdf, adams or auto)");
  o.klu_ordering = choice<KluOrdering>(r.klu_ordering, "klu_ordering", spelling);
  if (o.klu_ordering == KluOrdering::amd && (o.linear_solver == LinearSolverKind::gmres || o.method == SimulationMethod::expm))
    throw UsageError(option_value("klu_ordering", "amd", spelling) + " orders KLU's factorisation; " +
                     (o.linear_solver == LinearSolverKind::gmres ? option_value("linear_solver", "gmres", spelling)
                                                                 : option_value("method", "expm", spelling)) +
                     " does not use KLU (use the default ordering there)");
  o.coords = choice<Coordinates>(r.coords, "coords", spelling);
  o.controller = choice<Controller>(r.controller, "controller", spelling);
  o.verify = r.verify;
  o.drones_out = r.drones_out;
  o.csv_path = r.out;
  if (r.sample_period) o.sample_period = r.sample_period;  // else the file's simulation.sample_period
  o.threads = r.threads;
  o.force = r.force;
  if (r.export_system && o.sample_period)
    throw UsageError(option_name("export_system", spelling) + " exports the continuous loop x' = A x; it does not combine with " +
                     option_name("sample_period", spelling));
  apply_unreliable(scenario, r, spelling, o);
  check_range("u_max", ranges::u_max, r.u_max, spelling);
  o.u_max = r.u_max;  // nullopt: the file's limits
  if (r.anti_windup) o.anti_windup = choice<AntiWindup>(*r.anti_windup, "anti_windup", spelling);
  check_range("tau", ranges::tau, r.tau, spelling);
  o.tau = r.tau;  // nullopt: the file's inner_loop
  return o;
}

}  // namespace formpursuit
