// `formpursuit montecarlo`: parse the options, run the library's Monte Carlo
// (formpursuit/batch/montecarlo.hpp: threads, MPI ranks, the appended CSV, --resume) and print
// P(stable) with its Wilson interval, the margin quantiles, the worst sample and the rate.

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "commands.hpp"
#include "formpursuit/batch/montecarlo.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/core/interrupt.hpp"
#include "formpursuit/core/parallel.hpp"
#include "formpursuit/model/input_limit.hpp"

namespace formpursuit::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct MonteCarloArguments {
  std::string scenario;
  std::uint64_t samples{0};
  std::uint64_t seed{1};
  std::string w_dist, mu_eta_dist, mu_theta_dist, loss_dist, tau_dist, u_max_dist;
  bool vary_seeds{false};
  unsigned threads{0};
  bool simulate{false};
  bool force{false};
  std::string anti_windup;  ///< --anti-windup NAME: overrides limits.anti_windup for the runs
  CLI::Option* anti_windup_opt{nullptr};
  std::string out;
  bool resume{false};
  ProgressFlags progress;
};

MonteCarloSpec make_spec(const MonteCarloArguments& a) {
  MonteCarloSpec spec;
  spec.seed = a.seed;
  spec.w = Distribution::parse(a.w_dist, "--w-dist");
  spec.mu_eta = Distribution::parse(a.mu_eta_dist, "--mu-eta-dist");
  spec.mu_theta = Distribution::parse(a.mu_theta_dist, "--mu-theta-dist");
  spec.simulate = a.simulate;
  spec.force = a.force;
  spec.loss = Distribution::parse(a.loss_dist, "--loss-dist");
  spec.vary_seeds = a.vary_seeds;
  spec.tau = Distribution::parse(a.tau_dist, "--tau-dist");
  spec.u_max = Distribution::parse(a.u_max_dist, "--u-max-dist");
  return spec;
}

std::string vector_text(const std::vector<double>& v) {
  std::string s = "(";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + format_significant(v[i]);
  return s + ')';
}

void print_statistics(const MonteCarloEvaluator& ev, const MonteCarloSummary& s) {
  const MonteCarloSpec& spec = ev.spec();
  const Scenario& sc = ev.model().scenario;
  auto kept = [](const Distribution& d, double value) {
    return d.kind == Distribution::Kind::keep ? "scenario (" + format_significant(value) + ")" : d.describe();
  };
  std::cout << "formpursuit montecarlo: scenario \"" << escape_control(sc.name) << "\", " << s.samples << " samples, seed " << spec.seed
            << '\n'
            << "  w_i:      " << (spec.w.kind == Distribution::Kind::keep ? "scenario values" : spec.w.describe() + " (each drone independently)")
            << "\n  mu_eta:   " << kept(spec.mu_eta, sc.gains.mu_eta) << "\n  mu_theta: " << kept(spec.mu_theta, sc.gains.mu_theta)
            << '\n';
  std::cout << "P(stable) = " << format_significant(s.p_stable) << " (" << s.stable << " of " << s.samples
            << "), 95 % Wilson interval [" << format_significant(s.interval.lo) << ", "
            << format_significant(s.interval.hi) << "]\n";
  if (s.runs > 0)
    std::cout << "P(converged) = " << format_significant(s.p_converged) << " (" << s.converged << " of " << s.runs
              << " runs: max|e|(t_end) <= 1 % of max|e|(0)), 95 % Wilson interval [" << format_significant(s.converged_interval.lo)
              << ", " << format_significant(s.converged_interval.hi) << "]\n";
  if (s.rms_runs >= 2) {
    std::cout << "rms_error: mean " << format_significant(s.rms_mean) << " m (sd " << format_significant(s.rms_sd) << " m, "
              << s.rms_runs << " runs), 95 % confidence interval of the mean [" << format_significant(s.rms_ci_lo) << ", "
              << format_significant(s.rms_ci_hi) << "] m";
    if (s.rms_infinite) std::cout << "; " << s.rms_infinite << " diverged runs (rms_error inf) not included";
    std::cout << "\n";
    if (const auto c = rms_per_sigma(s, ev.model().scenario))
      std::cout << "rms_error per unit noise.sigma_p: " << format_significant(c->per_sigma) << " m per m, 95 % ["
                << format_significant(c->lo) << ", " << format_significant(c->hi)
                << "] (the unlimited sampled loop is linear in its noise: at this sigma_v / sigma_p, rms_error = c sigma_p)\n";
  }
  std::cout << "network margin (-network abscissa) quantiles: 5 % " << format_significant(s.margin_q05) << ", 50 % "
            << format_significant(s.margin_q50) << ", 95 % " << format_significant(s.margin_q95) << '\n';
  if (s.nan_samples) std::printf("samples with a nan abscissa (counted unstable): %llu\n", static_cast<unsigned long long>(s.nan_samples));
  if (s.worst) {
    const SampleParameters p = ev.parameters(*s.worst);
    std::cout << "worst sample: " << *s.worst << " (network abscissa " << format_significant(s.worst_abscissa)
              << "; w = " << vector_text(p.w) << ", mu_eta = " << format_significant(p.mu_eta)
              << ", mu_theta = " << format_significant(p.mu_theta) << ")\n";
  }
}

/// Wall rate and the rate per CPU-second: on a shared machine only the latter measures the code.
void print_rate(const MonteCarloArguments& a, const MonteCarloSummary& s, std::uint64_t computed, double seconds,
                double cpu_seconds, unsigned threads, std::uint64_t resumed) {
  const double rate = seconds > 0 ? static_cast<double>(computed) / seconds : 0.0;
  const double cpu_rate = cpu_seconds > 0 ? static_cast<double>(computed) / cpu_seconds : 0.0;
  std::printf("computed %llu samples in %.3f s on %u thread%s: %.0f samples/s", static_cast<unsigned long long>(computed),
              seconds, threads, threads == 1 ? "" : "s", rate);
  if (cpu_seconds > 0) std::printf(" (CPU %.3f s: %.0f samples per CPU-second)", cpu_seconds, cpu_rate);
  std::printf("\n");
  if (!a.out.empty())
    std::printf("CSV: %s (%llu rows%s)\n", a.out.c_str(), static_cast<unsigned long long>(s.samples),
                resumed ? (", " + std::to_string(resumed) + " of them from the resumed file").c_str() : "");
  std::fflush(stdout);
}

/// One process (SIGINT stops it with a file of complete rows, exit 130) or, under an MPI
/// launcher, rank r of P (1 thread per rank unless --threads; rank 0 prints).
int run_batch_command(const MonteCarloEvaluator& ev, const MonteCarloArguments& a, ChunkTransport* ranks) {
  MonteCarloRunOptions o;
  o.samples = a.samples;
  o.threads = a.threads ? a.threads : ranks ? 1 : worker_count(0);
  o.out = a.out;
  o.resume = a.resume;
  o.transport = ranks;
  std::optional<InterruptGuard> guard;  // under MPI, Ctrl-C is the launcher's
  if (!ranks) guard.emplace();
  if (guard) o.cancelled = [&guard] { return guard->cancelled(); };
  const auto start = Clock::now();
  const std::clock_t cpu_start = std::clock();
  // Under MPI every rank counts its own share: only rank 0 (or one process) reports.
  ProgressReporter progress(ranks && ranks->rank() != 0 ? ProgressMode::never : a.progress.mode(), "montecarlo", "samples");
  if (const auto report = progress.callback())
    o.progress = [report](std::uint64_t done, std::uint64_t todo) {
      report(static_cast<double>(done), static_cast<double>(todo));
    };
  const MonteCarloRun run = run_montecarlo(ev, o);
  progress.finish();
  if (!run.batch.root) return 0;
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  const double cpu_seconds = ranks ? 0.0 : static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  if ((guard && guard->cancelled()) || !run.complete) {
    std::cerr << "\nerror: interrupted after " << run.batch.rows() << " of " << a.samples << " samples"
              << (a.out.empty() ? "" : "; " + a.out + " holds every finished row: complete it with --resume") << '\n';
    return 130;
  }
  const unsigned size = ranks ? static_cast<unsigned>(ranks->size()) : 1;
  if (ranks) std::printf("MPI: %u ranks x %u thread%s\n", size, o.threads, o.threads == 1 ? "" : "s");
  print_statistics(ev, run.summary);
  print_rate(a, run.summary, run.batch.computed, seconds, cpu_seconds, o.threads * size, run.batch.resumed);
  return 0;
}

int run_command(const MonteCarloArguments& a) {
  check_sample_count(a.samples);
  require_resume_target(a.resume, a.out);
  const MonteCarloSpec spec = make_spec(a);  // usage errors before the scenario is read
  Scenario scenario = load_scenario_or_default(a.scenario);
  if (a.anti_windup_opt->count() > 0) scenario = with_anti_windup(scenario, a.anti_windup, a.simulate, "--anti-windup");
  const MonteCarloEvaluator ev(scenario, spec);
  return run_with_ranks([&](ChunkTransport* ranks) { return run_batch_command(ev, a, ranks); });
}

constexpr const char* kDescription =
    "Monte Carlo over the uncertain parameters: per sample k draw each drone's w_i (--w-dist, an\n"
    "absolute value replacing the scenario's), mu_eta and mu_theta; evaluate every drone's abscissa of\n"
    "Abar_ci(w_i), the network abscissa and stable = (network abscissa < 0). The design is computed\n"
    "once (only w changes Abar_ci; mu_eta, mu_theta change only the network terms).\n\n"
    "DIST: uniform:LO:HI | normal:MEAN:SD | fixed:V; an omitted DIST keeps the scenario's value.\n"
    "Row k depends only on (--seed, k) (counter-based SplitMix64 hashing, our own Box-Muller normal):\n"
    "the file is byte-identical for any --threads. Rows are appended and flushed as they finish; after\n"
    "Ctrl-C (exit 130) the file holds every finished row and --resume completes it without repeating\n"
    "or losing a row (the header and the first and last row are checked against these options, every\n"
    "row against the digest file FILE.digest written beside it).\n"
    "The summary gives P(stable) with a 95 % Wilson interval, the 5/50/95 % quantiles of the network\n"
    "margin -network_abscissa, the worst sample and the rate in samples/s; with --simulate also\n"
    "P(converged) (the runs' converged column) with its 95 % Wilson interval, the runs' rms_error\n"
    "(mean, sd, 95 % confidence interval of the mean; diverged runs counted apart) and, with a noise\n"
    "block and no actuator limit, rms_error per unit noise.sigma_p (the loop is linear in its noise).\n"
    "--simulate refuses a base design that is not certified (analyze exit 4) with exit 4, as simulate\n"
    "does, unless --force.\n\n"
    "Examples:\n"
    "  formpursuit montecarlo --samples 100000 --w-dist uniform:-2:5 --out mc.csv\n"
    "  formpursuit montecarlo --samples 100000 --w-dist uniform:-2:5 --out mc.csv --resume\n"
    "  formpursuit montecarlo --samples 20 --w-dist normal:0.5:1 --simulate --out mcsim.csv\n\n"
    "CSV: sample,w_<id>...,mu_eta,mu_theta,abscissa_<id>...,network_abscissa,stable (stable 1 or 0;\n"
    "samples numbered from 0), with --simulate also final_error,settling_time,peak_u,converged,rms_error,\n"
    "saturated_fraction, then loss with --loss-dist, link_seed,noise_seed with --vary-seeds, tau with\n"
    "--tau-dist, u_max with --u-max-dist and switch_seed with --vary-seeds on random switching.\n"
    "--loss-dist DIST (fixed or uniform within [0, 1]) draws links.loss per sample and --vary-seeds runs\n"
    "sample k with link and noise seeds derived from (seed, k) (both need --simulate; links and noise\n"
    "need the scenario's simulation.sample_period: the sampled law; docs/sampled-data.md section 8); on\n"
    "a scenario with random switching --vary-seeds also derives sample k's switching seed (docs/switching.md).\n"
    "A switching scenario is designed on its reference graph (as simulate does): the abscissae are that\n"
    "graph's, and each sample simulates the switched loop.\n"
    "--tau-dist DIST (fixed or uniform, values >= 0, s) draws every drone's inner-loop lag per sample\n"
    "(model.md section 12): the abscissae are those of Abar_ci(w_i, tau); a column tau.\n"
    "--u-max-dist DIST (fixed or uniform, values > 0, m/s^2 per axis) draws every drone's actuator limit\n"
    "per sample (needs --simulate: sample k runs simulate --u-max A_k; the abscissae are the linear loop's,\n"
    "a limit is not in them); a column u_max; --anti-windup NAME (with --simulate) overrides the file's\n"
    "limits.anti_windup for every run. See docs/flight-loop.md.\n"
    "See docs/robustness.md.";

}  // namespace

Action register_montecarlo(CLI::App& app) {
  auto a = std::make_shared<MonteCarloArguments>();
  CLI::App* cmd = app.add_subcommand("montecarlo", kDescription);
  add_scenario_option(*cmd, a->scenario);
  cmd->add_option("--samples", a->samples, "number of samples, 1 .. 100000000 (kMaxSamples)")->type_name("N")->required()->check(count_in(ranges::samples));
  cmd->add_option("--seed", a->seed, "random seed, 0 .. 2^64 - 1 (default 1)")->type_name("S")->check(count_in(ranges::seed));
  cmd->add_option("--w-dist", a->w_dist, "distribution of each drone's w_i (default: the scenario's values)")->type_name("DIST");
  cmd->add_option("--mu-eta-dist", a->mu_eta_dist, "distribution of mu_eta (default: the scenario's)")->type_name("DIST");
  cmd->add_option("--mu-theta-dist", a->mu_theta_dist, "distribution of mu_theta (default: the scenario's)")->type_name("DIST");
  cmd->add_option("--threads", a->threads, "worker threads (default or 0: the number of cores; 1 per rank under MPI)")->type_name("K")->check(thread_count());
  cmd->add_flag("--simulate", a->simulate, "also simulate every sample: final_error, settling_time, peak_u, converged, rms_error (slow)");
  cmd->add_flag("--force", a->force,
                "with --simulate: run a design that is not certified (refused otherwise, exit 4), and simulate "
                "samples whose design is not certified");
  cmd->add_option("--loss-dist", a->loss_dist, "distribution of links.loss per sample, fixed or uniform in [0, 1] (with --simulate)")
      ->type_name("DIST");
  cmd->add_option("--tau-dist", a->tau_dist, "distribution of every drone's inner-loop lag tau per sample, s (fixed or uniform, >= 0)")
      ->type_name("DIST");
  cmd->add_option("--u-max-dist", a->u_max_dist,
                  "distribution of every drone's actuator limit u_max per sample, m/s^2 (fixed or uniform, > 0; with --simulate)")
      ->type_name("DIST");
  cmd->add_flag("--vary-seeds", a->vary_seeds,
                "sample k's link, noise and (random switching) switching seeds derived from (seed, k) (with --simulate)");
  a->anti_windup_opt = cmd->add_option("--anti-windup", a->anti_windup,
                  "with --simulate: the runs' anti-windup scheme (none or observer), overriding limits.anti_windup")
      ->type_name("NAME");
  cmd->add_option("--out", a->out, "append the rows to this CSV as they finish")->type_name("FILE.csv");
  cmd->add_flag("--resume", a->resume, "complete an interrupted --out file instead of starting over");
  add_progress_flags(*cmd, a->progress);
  return [a] { return run_command(*a); };
}

}  // namespace formpursuit::cli
