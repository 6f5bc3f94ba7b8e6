// `formpursuit montecarlo`: draw (w_i, mu_eta, mu_theta) per sample, evaluate the network
// abscissa (and optionally simulate), append the CSV as rows finish, resume an interrupted
// file, and summarise P(stable) with its Wilson interval.

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <csignal>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/batch/montecarlo.hpp"

#ifdef FORMPURSUIT_WITH_MPI
#include <mpi.h>

#include <condition_variable>
#include <deque>
#include <mutex>
#endif

namespace formpursuit::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct MonteCarloArguments {
  std::string scenario;
  std::uint64_t samples{0};
  std::uint64_t seed{1};
  std::string w_dist, mu_eta_dist, mu_theta_dist;
  unsigned threads{0};
  bool simulate{false};
  std::string out;
  bool resume{false};
};

std::atomic<bool> g_interrupted{false};
extern "C" void on_montecarlo_interrupt(int) { g_interrupted.store(true); }

/// SIGINT only sets a flag: the engine stops starting samples, the rows already started are
/// finished and written, and the command exits 130 with a complete-rows file.
class InterruptGuard {
 public:
  InterruptGuard() {
    g_interrupted.store(false);
    previous_ = std::signal(SIGINT, on_montecarlo_interrupt);
  }
  ~InterruptGuard() { std::signal(SIGINT, previous_ == SIG_ERR ? SIG_DFL : previous_); }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

 private:
  void (*previous_)(int){SIG_DFL};
};

/// Appends rows and flushes them, so an interruption (or a crash) loses no finished row.
class RowFile {
 public:
  RowFile(const std::string& path, bool append) : path_(path) {
    file_ = std::fopen(path.c_str(), append ? "ab" : "wb");
    if (!file_) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  }
  ~RowFile() {
    if (file_) std::fclose(file_);
  }
  RowFile(const RowFile&) = delete;
  RowFile& operator=(const RowFile&) = delete;
  void write(const std::string& text) {
    if (std::fwrite(text.data(), 1, text.size(), file_) != text.size() || std::fflush(file_) != 0)
      throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno));
  }

 private:
  std::string path_;
  std::FILE* file_{nullptr};
};

/// A one-line progress bar with rate and ETA, only when stderr is a terminal.
std::function<void(std::uint64_t)> progress_bar(std::uint64_t todo, Clock::time_point start) {
  if (!::isatty(STDERR_FILENO) || todo == 0) return {};
  auto last = std::make_shared<Clock::time_point>();
  return [=](std::uint64_t done) {
    const auto now = Clock::now();
    if (done < todo && now - *last < std::chrono::milliseconds(100)) return;
    *last = now;
    const double elapsed = std::chrono::duration<double>(now - start).count();
    const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
    const double eta = rate > 0 ? static_cast<double>(todo - done) / rate : 0.0;
    const int width = 30, filled = static_cast<int>(width * static_cast<double>(done) / static_cast<double>(todo));
    std::fprintf(stderr, "\r[%.*s%*s] %5.1f %% %llu/%llu  %.0f samples/s  ETA %.0f s ", filled,
                 "##############################", width - filled, "", 100.0 * static_cast<double>(done) / static_cast<double>(todo),
                 static_cast<unsigned long long>(done), static_cast<unsigned long long>(todo), rate, eta);
    if (done >= todo) std::fprintf(stderr, "\r%*s\r", 90, "");
    std::fflush(stderr);
  };
}

MonteCarloSpec make_spec(const MonteCarloArguments& a) {
  MonteCarloSpec spec;
  spec.seed = a.seed;
  spec.w = Distribution::parse(a.w_dist, "--w-dist");
  spec.mu_eta = Distribution::parse(a.mu_eta_dist, "--mu-eta-dist");
  spec.mu_theta = Distribution::parse(a.mu_theta_dist, "--mu-theta-dist");
  spec.simulate = a.simulate;
  return spec;
}

/// --resume: the rows already in the file, checked (header, sequence, and the first and last
/// row recomputed byte for byte, which catches another seed or distribution), the partial
/// last line cut off.
ExistingRows prepare_resume(const MonteCarloEvaluator& ev, const MonteCarloArguments& a) {
  ExistingRows e = read_existing_rows(a.out, ev.header(), ev.columns(), ev.network_column());
  if (e.rows > a.samples)
    throw UsageError("--resume: " + a.out + " already has " + std::to_string(e.rows) + " rows, more than --samples " +
                     std::to_string(a.samples));
  auto check = [&](std::uint64_t k, const std::string& text) {
    if (ev.row(ev.evaluate(k)) != text)
      throw UsageError("--resume: row " + std::to_string(k) + " of " + a.out +
                       " differs from what this seed and these distributions give; rerun without --resume to start over");
  };
  if (e.rows > 0 && !ev.spec().simulate) {  // simulated rows are too slow to recompute here
    check(0, e.first_row);
    check(e.rows - 1, e.last_row);
  }
  if (e.exists) std::filesystem::resize_file(a.out, e.valid_bytes);
  return e;
}

std::string vector_text(const std::vector<double>& v) {
  std::ostringstream s;
  s << '(';
  for (std::size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i];
  s << ')';
  return s.str();
}

void print_statistics(const MonteCarloEvaluator& ev, const MonteCarloSummary& s) {
  const MonteCarloSpec& spec = ev.spec();
  const Scenario& sc = ev.model().scenario;
  auto kept = [](const Distribution& d, double value) {
    std::ostringstream text;
    if (d.kind == Distribution::Kind::keep) text << "scenario (" << value << ")";
    else text << d.describe();
    return text.str();
  };
  std::cout << "formpursuit montecarlo: scenario \"" << sc.name << "\", " << s.samples << " samples, seed " << spec.seed
            << '\n'
            << "  w_i:      " << (spec.w.kind == Distribution::Kind::keep ? "scenario values" : spec.w.describe() + " (each drone independently)")
            << "\n  mu_eta:   " << kept(spec.mu_eta, sc.gains.mu_eta) << "\n  mu_theta: " << kept(spec.mu_theta, sc.gains.mu_theta)
            << '\n';
  std::printf("P(stable) = %.6g (%llu of %llu), 95 %% Wilson interval [%.6g, %.6g]\n", s.p_stable,
              static_cast<unsigned long long>(s.stable), static_cast<unsigned long long>(s.samples), s.interval.lo,
              s.interval.hi);
  std::printf("network margin (-network abscissa) quantiles: 5 %% %.6g, 50 %% %.6g, 95 %% %.6g\n", s.margin_q05,
              s.margin_q50, s.margin_q95);
  if (s.nan_samples) std::printf("samples with a nan abscissa (counted unstable): %llu\n", static_cast<unsigned long long>(s.nan_samples));
  if (s.worst) {
    const SampleParameters p = ev.parameters(*s.worst);
    std::cout << "worst sample: " << *s.worst << " (network abscissa " << s.worst_abscissa << "; w = " << vector_text(p.w)
              << ", mu_eta = " << p.mu_eta << ", mu_theta = " << p.mu_theta << ")\n";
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

/// The rows of this run's file: the header (fresh) or the checked resumed prefix.
struct OutputFile {
  ExistingRows existing;
  std::unique_ptr<RowFile> file;
};

OutputFile open_output(const MonteCarloEvaluator& ev, const MonteCarloArguments& a) {
  OutputFile out;
  if (a.resume) out.existing = prepare_resume(ev, a);
  if (!a.out.empty()) {
    const bool append = a.resume && out.existing.valid_bytes > 0;
    out.file = std::make_unique<RowFile>(a.out, append);
    if (!append) out.file->write(ev.header());
  }
  return out;
}

EngineOptions engine_options(const MonteCarloArguments& a, std::uint64_t begin, unsigned default_threads) {
  EngineOptions o;
  o.begin = begin;
  o.end = a.samples;
  o.threads = a.threads ? a.threads : default_threads;
  o.chunk_size = a.simulate ? 1 : 256;  // a simulated sample takes ~0.1 s: keep rows flowing
  return o;
}

int run_serial(const MonteCarloEvaluator& ev, const MonteCarloArguments& a) {
  OutputFile out = open_output(ev, a);
  std::vector<SampleOutcome> outcomes = std::move(out.existing.outcomes);
  outcomes.reserve(std::min<std::uint64_t>(a.samples, 1u << 22));  // grows beyond that as needed
  EngineOptions o = engine_options(a, out.existing.rows, std::max(1u, std::thread::hardware_concurrency()));
  const InterruptGuard guard;
  o.cancelled = [] { return g_interrupted.load(); };
  const auto start = Clock::now();
  const std::clock_t cpu_start = std::clock();
  o.tick = progress_bar(o.end - o.begin, start);
  const std::uint64_t computed = run_chunks(ev, o, [&](Chunk&& c) {
    if (out.file) out.file->write(c.text);
    outcomes.insert(outcomes.end(), c.outcomes.begin(), c.outcomes.end());
  });
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  const double cpu_seconds = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  if (g_interrupted.load() || outcomes.size() < a.samples) {
    std::cerr << "\nerror: interrupted after " << outcomes.size() << " of " << a.samples << " samples"
              << (a.out.empty() ? "" : "; " + a.out + " holds every finished row: complete it with --resume") << '\n';
    return 130;
  }
  const MonteCarloSummary summary = summarize(outcomes);
  print_statistics(ev, summary);
  print_rate(a, summary, computed, seconds, cpu_seconds, o.threads, out.existing.rows);
  return 0;
}

#ifdef FORMPURSUIT_WITH_MPI

/// True when an MPI launcher started us (mpirun and srun set one of these): only then is MPI
/// initialised, so a plain run neither pays for it nor needs a launcher.
bool launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(name)) return true;
  return false;
}

class MpiSession {
 public:
  MpiSession() {
    int provided = 0;
    // Only the main thread of each rank calls MPI (workers just compute).
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
  }
  ~MpiSession() { MPI_Finalize(); }
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank{0};
  int size{1};
};

constexpr int kTextTag = 1, kOutcomeTag = 2;

void send_chunk(const Chunk& c) {
  MPI_Send(c.text.data(), static_cast<int>(c.text.size()), MPI_CHAR, 0, kTextTag, MPI_COMM_WORLD);
  std::vector<double> packed;  // network abscissas, then the stable flags
  for (const auto& o : c.outcomes) packed.push_back(o.network_abscissa);
  for (const auto& o : c.outcomes) packed.push_back(o.stable ? 1.0 : 0.0);
  MPI_Send(packed.data(), static_cast<int>(packed.size()), MPI_DOUBLE, 0, kOutcomeTag, MPI_COMM_WORLD);
}

Chunk receive_chunk(int from, std::uint64_t first) {
  MPI_Status status;
  int count = 0;
  MPI_Probe(from, kTextTag, MPI_COMM_WORLD, &status);
  MPI_Get_count(&status, MPI_CHAR, &count);
  Chunk c;
  c.first = first;
  c.text.resize(static_cast<std::size_t>(count));
  MPI_Recv(c.text.data(), count, MPI_CHAR, from, kTextTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  MPI_Probe(from, kOutcomeTag, MPI_COMM_WORLD, &status);
  MPI_Get_count(&status, MPI_DOUBLE, &count);
  std::vector<double> packed(static_cast<std::size_t>(count));
  MPI_Recv(packed.data(), count, MPI_DOUBLE, from, kOutcomeTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  const std::size_t n = packed.size() / 2;
  for (std::size_t k = 0; k < n; ++k) c.outcomes.push_back({first + k, packed[k], packed[n + k] != 0.0});
  return c;
}

/// Rank 0's own share, computed on a background thread while the main thread (the only one
/// that calls MPI) merges every rank's chunks in global order.
class LocalShare {
 public:
  LocalShare(const MonteCarloEvaluator& ev, EngineOptions o)
      : thread_([this, &ev, o] {
          try {
            run_chunks(ev, o, [this](Chunk&& c) {
              std::lock_guard lock(mutex_);
              queue_.push_back(std::move(c));
              ready_.notify_one();
            });
          } catch (...) {
            std::lock_guard lock(mutex_);
            error_ = std::current_exception();
            ready_.notify_one();
          }
        }) {}
  ~LocalShare() { thread_.join(); }
  LocalShare(const LocalShare&) = delete;
  LocalShare& operator=(const LocalShare&) = delete;
  Chunk next() {
    std::unique_lock lock(mutex_);
    ready_.wait(lock, [this] { return !queue_.empty() || error_; });
    if (error_) std::rethrow_exception(error_);
    Chunk c = std::move(queue_.front());
    queue_.pop_front();
    return c;
  }

 private:
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<Chunk> queue_;
  std::exception_ptr error_;
  std::thread thread_;  // last: starts after the members it uses exist
};

/// Rank r computes chunks j with j % P == r; rank 0 receives them in order and writes the same
/// file as one process would. A failure on any rank aborts the job (MPI_Abort): the rows
/// written so far are complete and --resume completes them.
int run_distributed(const MonteCarloEvaluator& ev, const MonteCarloArguments& a, const MpiSession& mpi) {
  long long begin = 0;  // rank 0 decides (resume) and tells the others; < 0: rank 0 failed
  OutputFile out;
  std::exception_ptr failure;
  if (mpi.rank == 0) {
    try {
      out = open_output(ev, a);
      begin = static_cast<long long>(out.existing.rows);
    } catch (...) {
      failure = std::current_exception();
      begin = -1;
    }
  }
  MPI_Bcast(&begin, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  if (failure) std::rethrow_exception(failure);
  if (begin < 0) return 0;  // rank 0 reports the error and its exit code
  EngineOptions o = engine_options(a, static_cast<std::uint64_t>(begin), 1);
  o.stride = static_cast<std::uint64_t>(mpi.size);
  o.offset = static_cast<std::uint64_t>(mpi.rank);
  if (mpi.rank != 0) {
    run_chunks(ev, o, [](Chunk&& c) { send_chunk(c); });
    return 0;
  }
  std::vector<SampleOutcome> outcomes = std::move(out.existing.outcomes);
  const auto start = Clock::now();
  const auto progress = progress_bar(o.end - o.begin, start);
  const std::uint64_t total = (o.end - o.begin + o.chunk_size - 1) / o.chunk_size;
  std::uint64_t computed = 0;
  {
    LocalShare local(ev, o);
    for (std::uint64_t j = 0; j < total; ++j) {
      const int owner = static_cast<int>(j % o.stride);
      Chunk c = owner == 0 ? local.next() : receive_chunk(owner, o.begin + j * o.chunk_size);
      if (out.file) out.file->write(c.text);
      computed += c.outcomes.size();
      outcomes.insert(outcomes.end(), c.outcomes.begin(), c.outcomes.end());
      if (progress) progress(computed);
    }
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf("MPI: %d ranks x %u thread%s\n", mpi.size, o.threads, o.threads == 1 ? "" : "s");
  const MonteCarloSummary summary = summarize(outcomes);
  print_statistics(ev, summary);
  print_rate(a, summary, computed, seconds, 0.0, o.threads * static_cast<unsigned>(mpi.size), out.existing.rows);
  return 0;
}

/// Runs `body`; any exception on any rank aborts the whole job after the usual error line
/// (a blocked peer would otherwise wait forever).
int guarded(const MpiSession& mpi, const std::function<int()>& body) {
  try {
    return body();
  } catch (const UsageError& e) {
    if (mpi.rank == 0) std::cerr << "error: " << e.what() << std::endl;
    MPI_Abort(MPI_COMM_WORLD, 2);
  } catch (const std::exception& e) {
    std::cerr << "error: rank " << mpi.rank << ": " << e.what() << std::endl;
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  return 1;
}

#endif

int run_montecarlo(const MonteCarloArguments& a) {
  if (a.samples == 0) throw UsageError("--samples must be at least 1");
  if (a.resume && a.out.empty()) throw UsageError("--resume needs --out FILE (the file to complete)");
  const MonteCarloSpec spec = make_spec(a);  // usage errors before the scenario is read
  const Scenario scenario = load_scenario_or_default(a.scenario);
  const MonteCarloEvaluator ev(scenario, spec);
#ifdef FORMPURSUIT_WITH_MPI
  if (launched_by_mpi()) {
    const MpiSession mpi;
    if (mpi.size > 1) return guarded(mpi, [&] { return run_distributed(ev, a, mpi); });
  }
#endif
  return run_serial(ev, a);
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
    "or losing a row (the header and the first and last row are checked against these options).\n"
    "The summary gives P(stable) with a 95 % Wilson interval, the 5/50/95 % quantiles of the network\n"
    "margin -network_abscissa, the worst sample and the rate in samples/s.\n\n"
    "Examples:\n"
    "  formpursuit montecarlo --samples 100000 --w-dist uniform:-2:5 --out mc.csv\n"
    "  formpursuit montecarlo --samples 100000 --w-dist uniform:-2:5 --out mc.csv --resume\n"
    "  formpursuit montecarlo --samples 20 --w-dist normal:0.5:1 --simulate --out mcsim.csv\n\n"
    "CSV: sample,w_<id>...,mu_eta,mu_theta,abscissa_<id>...,network_abscissa,stable (stable 1 or 0;\n"
    "samples numbered from 0), with --simulate also final_error,settling_time,peak_u.\n"
    "See docs/robustness.md.";

/// Digits only, at least `minimum`: CLI11 would silently wrap "-5" into a huge unsigned value.
CLI::Validator whole_number(unsigned minimum) {
  return CLI::Validator(
      [minimum](std::string& text) -> std::string {
        bool ok = !text.empty() && text.size() <= 20 &&
                  std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
        try {
          ok = ok && std::stoull(text) >= minimum;
        } catch (const std::out_of_range&) {
          ok = false;  // beyond 2^64 - 1
        }
        if (!ok)
          return "expected a whole number >= " + std::to_string(minimum) + ", got '" + text + "'";
        return {};
      },
      "", "whole number");
}

}  // namespace

Action register_montecarlo(CLI::App& app) {
  auto a = std::make_shared<MonteCarloArguments>();
  CLI::App* cmd = app.add_subcommand("montecarlo", kDescription);
  add_scenario_option(*cmd, a->scenario);
  cmd->add_option("--samples", a->samples, "number of samples")->type_name("N")->required()->check(whole_number(1));
  cmd->add_option("--seed", a->seed, "random seed, 0 .. 2^64 - 1 (default 1)")->type_name("S")->check(whole_number(0));
  cmd->add_option("--w-dist", a->w_dist, "distribution of each drone's w_i (default: the scenario's values)")->type_name("DIST");
  cmd->add_option("--mu-eta-dist", a->mu_eta_dist, "distribution of mu_eta (default: the scenario's)")->type_name("DIST");
  cmd->add_option("--mu-theta-dist", a->mu_theta_dist, "distribution of mu_theta (default: the scenario's)")->type_name("DIST");
  cmd->add_option("--threads", a->threads, "worker threads (default or 0: the number of cores; 1 per rank under MPI)")->type_name("K")->check(thread_count());
  cmd->add_flag("--simulate", a->simulate, "also simulate every sample: final_error, settling_time, peak_u (slow)");
  cmd->add_option("--out", a->out, "append the rows to this CSV as they finish")->type_name("FILE.csv");
  cmd->add_flag("--resume", a->resume, "complete an interrupted --out file instead of starting over");
  return [a] { return run_montecarlo(*a); };
}

}  // namespace formpursuit::cli
