// Issue 10 items 7, 9, 10, 11 and the progress display: the certificate's one verdict
// (analyze exit 4, simulate refusing without --force), the one range table of the file and the
// command line, strict numbers, bounded counts, `error: interrupted`, escaped user text.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/core/interrupt.hpp"
#include "formpursuit/core/progress.hpp"
#include "formpursuit/model/ranges.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using test::expect_one_error_line;
using test::run_cli;

const std::string kUncertified = test::uncertified_scenario_path();

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/formpursuit-hardening-" + std::to_string(::getpid()) + "-" + name;
  std::ofstream(path) << text;
  return path;
}

/// The paper scenario's text with `from` replaced by `to`.
std::string paper_variant(const std::string& name, const std::string& from, const std::string& to) {
  std::ifstream f(test::source_path("data/scenarios/paper-sec4.json"));
  std::stringstream ss;
  ss << f.rdbuf();
  std::string text = ss.str();
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return write_file(name, text);
}

// ------------------------------------------------------------------ item 7: the certificate

TEST(Certified, PaperDesignIsCertified) {
  const NetworkCertificate c = certify_network(paper_scenario());
  EXPECT_TRUE(c.certified());
  EXPECT_TRUE(c.nominal_failures().empty());
  EXPECT_TRUE(c.all_robust());
}

// One failing nominal check (here a placement error beyond 1e-8) makes the design uncertified
// and all_robust false, although every Abar_ci(w_i) is still Hurwitz.
TEST(Certified, AFailingNominalCheckIsNotCertifiedAndNotAllRobust) {
  NetworkCertificate c = certify_network(paper_scenario());
  c.drones[3].placement_error = 1.67;
  EXPECT_FALSE(c.certified());
  EXPECT_FALSE(c.all_robust());
  ASSERT_EQ(c.nominal_failures().size(), 1u);
  EXPECT_NE(c.nominal_failures()[0].find("drone 4: Abar_ci(0) eigenvalues differ from the requested poles by 1.67"),
            std::string::npos)
      << c.nominal_failures()[0];
  EXPECT_THROW(require_certified(c), DesignError);
  c.drones[3].placement_error = 0.0;
  c.design.riccati.residual = 1e-5;
  EXPECT_FALSE(c.certified());
  c.design.riccati.residual = 0.0;
  c.drones[0].regulator.output_residual = 1e-3;
  EXPECT_FALSE(c.certified());
}

TEST(Certified, SimulateRefusesAnUncertifiedDesignUnlessForced) {
  NetworkCertificate c = certify_network(paper_scenario());
  c.drones[1].placement_error = 0.5;
  SimulationOptions o;
  o.t_end = 0.1;
  EXPECT_THROW((void)prepare_simulation(paper_scenario(), c, o), DesignError);
  o.force = true;
  const SimulationSummary s = simulate(paper_scenario(), c, o);
  EXPECT_FALSE(s.certified);
  EXPECT_EQ(s.nominal_failures.size(), 1u);
  std::ostringstream text;
  print_summary(text, s);
  EXPECT_NE(text.str().find("certificate: UNCERTIFIED (forced): 1 nominal check fails: drone 2:"), std::string::npos)
      << text.str();
}

TEST(CertifiedCli, AnalyzeOfAFailingDesignWritesTheWholeReportThenExits4) {
  const auto r = run_cli("analyze " + kUncertified);
  expect_one_error_line(r, 4, "error: design infeasible: the nominal design is not certified:");
  EXPECT_NE(r.out.find("check(s) FAIL"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Feedforward baseline"), std::string::npos);  // the report is complete
  EXPECT_EQ(r.out.find("All checks PASS"), std::string::npos);
}

TEST(CertifiedCli, AnalyzeJsonOfAFailingDesignSaysNotCertifiedAndNotAllRobust) {
  const auto r = run_cli("analyze " + kUncertified + " --json -");
  EXPECT_EQ(r.exit_code, 4) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["certified"], false);
  EXPECT_EQ(j["all_robust"], false);
  EXPECT_FALSE(j["nominal_failures"].empty());
  for (const auto& d : j["drones"]) EXPECT_EQ(d["robust"], true);  // only the nominal checks fail
  const auto paper = nlohmann::json::parse(run_cli("analyze --json -").out);
  EXPECT_EQ(paper["certified"], true);
  EXPECT_TRUE(paper["nominal_failures"].empty());
}

TEST(CertifiedCli, SimulateRefusesAFailingDesignAndRunsItWithForceLabelled) {
  const auto refused = run_cli("simulate " + kUncertified);
  expect_one_error_line(refused, 4, "simulate refuses to run it; --force runs it anyway");
  EXPECT_TRUE(refused.out.empty()) << refused.out;
  const auto forced = run_cli("simulate " + kUncertified + " --force");
  EXPECT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_NE(forced.out.find("certificate: UNCERTIFIED (forced):"), std::string::npos) << forced.out;
  // A certified run has no such line (the summary is byte-identical to before).
  EXPECT_EQ(run_cli("simulate --t-end 1").out.find("certificate:"), std::string::npos);
}

// A w_i outside W_i stays a finding: exit 0, a FAIL line.
TEST(CertifiedCli, AWOutsideItsRobustnessSetIsStillAFinding) {
  const std::string path = paper_variant("w-outside.json", "\"k_nominal\": 1, \"w\": 0.5", "\"k_nominal\": 1, \"w\": -5");
  const auto r = run_cli("analyze " + path);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("w_i outside the robustness set"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(run_cli("analyze " + path + " --json -").out);
  EXPECT_EQ(j["certified"], true);
  EXPECT_EQ(j["all_robust"], false);
}

// ------------------------------------------------------------------ item 10: one range table

TEST(StrictNumbers, OnlyDecimalNumbersAreRead) {
  for (const char* ok : {"12", "-0.5", "+2", ".5", "5.", "1e-3", "2.5E+4", "0"}) EXPECT_TRUE(parse_decimal(ok)) << ok;
  EXPECT_EQ(*parse_decimal("1e-3"), 1e-3);
  EXPECT_EQ(*parse_decimal("-0.5"), -0.5);
  for (const char* bad : {"0x10", "1e-2x", " 1", "1 ", "", "-", ".", "e5", "1e", "nan", "inf", "1e999", "0x1p3", "1,5", "--1"})
    EXPECT_FALSE(parse_decimal(bad)) << bad;
  EXPECT_EQ(*parse_decimal("inf", true), std::numeric_limits<double>::infinity());
  EXPECT_EQ(*parse_decimal("-inf", true), -std::numeric_limits<double>::infinity());
  EXPECT_FALSE(parse_decimal("nan", true));
}

TEST(RangeTable, BoundsAndWording) {
  EXPECT_EQ(range_expectation(ranges::t_end), "a positive number (> 0)");
  EXPECT_EQ(range_expectation(ranges::rtol), "a number >= 1e-15");
  EXPECT_EQ(range_expectation(ranges::w), "a finite number");
  const RealRange u_max{"limits.u_max", "--u-max", 0.0, true, ranges::kInfinity, false, true, ""};
  EXPECT_EQ(range_expectation(u_max), "a positive number (> 0) (or inf)");
  EXPECT_TRUE(in_range(u_max, std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(in_range(ranges::dt, std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(in_range(ranges::w, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(range_violation(ranges::rtol, 1e-15));
  EXPECT_EQ(*range_violation(ranges::rtol, 1e-300),
            "expected a number >= 1e-15, got 1e-300; " + std::string(ranges::rtol.fix));
  EXPECT_EQ(*option_text_violation(ranges::dt, "0x10"),
            "expected a positive number (> 0) (decimal digits, like 0.05 or 1e-3), got '0x10'; the output step must be > 0 s");
  EXPECT_EQ(*count_text_violation(ranges::sweep_count, "1e9"), "expected a whole number 1 .. 1000000, got '1e9'");
  EXPECT_EQ(*count_text_violation(ranges::seed, "18446744073709551616"),
            "expected a whole number 0 .. 18446744073709551615, got '18446744073709551616'");
  EXPECT_FALSE(count_text_violation(ranges::seed, "18446744073709551615"));
  EXPECT_EQ(*output_grid_violation(0.05, 0.1), "expected dt <= t_end (0.05), got 0.1");
  for (const RealRange* r : ranges::kAll) EXPECT_FALSE(r->file.empty() && r->option.empty());
}

// The same value: exit 3 naming the JSON path from the file, exit 2 naming the option from the
// command line, the same words after the name.
TEST(RangeTableCli, TheFileAndTheCommandLineAgree) {
  const std::string file = paper_variant("rtol.json", "\"rtol\": 1e-10", "\"rtol\": 1e-300");
  const auto from_file = run_cli("simulate " + file);
  expect_one_error_line(from_file, 3, "error: simulation.rtol: expected a number >= 1e-15, got 1e-300");
  const auto from_option = run_cli("simulate --rtol 1e-300");
  expect_one_error_line(from_option, 2, "error: --rtol: expected a number >= 1e-15, got 1e-300");
  const auto tail = [](const std::string& err) { return err.substr(err.find("expected"), err.find(" (run with") - err.find("expected")); };
  EXPECT_EQ(tail(from_file.err).substr(0, tail(from_option.err).size()), tail(from_option.err));

  const std::string zero = paper_variant("t-end-0.json", "\"t_end\": 60", "\"t_end\": 0");
  expect_one_error_line(run_cli("simulate " + zero), 3, "simulation.t_end: expected a positive number (> 0), got 0");
  expect_one_error_line(run_cli("simulate --t-end 0"), 2, "--t-end: expected a positive number (> 0), got 0");
  const std::string dt = paper_variant("dt.json", "\"t_end\": 60, \"dt\": 0.05", "\"t_end\": 0.05, \"dt\": 0.1");
  expect_one_error_line(run_cli("simulate " + dt), 3, "simulation.dt: expected dt <= t_end (0.05), got 0.1");
  expect_one_error_line(run_cli("simulate --t-end 0.05 --dt 0.1"), 2, "expected dt <= t_end (0.05), got 0.1");
}

TEST(RangeTableCli, NumbersAreReadStrictly) {
  expect_one_error_line(run_cli("simulate --dt 0x10 --t-end 32"), 2, "--dt: expected a positive number (> 0)");
  expect_one_error_line(run_cli("simulate --dt 1e-2x"), 2, "got '1e-2x'");
  expect_one_error_line(run_cli("simulate --atol nan"), 2, "--atol: expected a positive number (> 0)");
  expect_one_error_line(run_cli("robust --w-min inf"), 2, "--w-min: expected a finite number");
  expect_one_error_line(run_cli("analyze --sample-period 1e-12"), 2, "--sample-period: expected a number >= 1e-09");
  expect_one_error_line(run_cli("sweep --param w --from 0x1 --to 1 --count 2"), 2, "--from: expected a finite number");
}

// ------------------------------------------------------------------ item 9: bounded counts

TEST(BoundedCounts, EveryCountIsRefusedBeyondItsBoundWithTheSameWords) {
  expect_one_error_line(run_cli("sweep --param w --from 0 --to 1 --count 1e9"), 2,
                        "--count: expected a whole number 1 .. 1000000, got '1e9'");
  expect_one_error_line(run_cli("sweep --param w --from 0 --to 1 --count 1000001"), 2,
                        "--count: expected a whole number 1 .. 1000000, got '1000001'");
  expect_one_error_line(run_cli("robust --curve-points 1e9"), 2,
                        "--curve-points: expected a whole number 2 .. 10000000, got '1e9'");
  expect_one_error_line(run_cli("robust --curve-points 1"), 2, "--curve-points: expected a whole number 2 .. 10000000");
  expect_one_error_line(run_cli("montecarlo --samples 1e9"), 2,
                        "--samples: expected a whole number 1 .. 100000000, got '1e9'");
  expect_one_error_line(run_cli("montecarlo --samples 100000001"), 2, "--samples: expected a whole number 1 .. 100000000");
  expect_one_error_line(run_cli("montecarlo --samples 5 --seed -1"), 2,
                        "--seed: expected a whole number 0 .. 18446744073709551615, got '-1'");
  expect_one_error_line(run_cli("analyze --threads 4097"), 2, "--threads: expected a whole number 0 .. 4096");
}

// ------------------------------------------------------------------ item 11: messages

TEST(Messages, IdsAboveTheIntLimitNameTheLimit) {
  const std::string file = paper_variant("big-id.json", "{ \"id\": 4,", "{ \"id\": 2147483648,");
  expect_one_error_line(run_cli("analyze " + file), 3, "of at most 2147483647, got 2147483648");
  expect_one_error_line(run_cli("simulate --drones-out 2147483648"), 2, "whole numbers 1 .. 2147483647");
}

TEST(Messages, ControlCharactersInUserTextAreEscaped) {
  EXPECT_EQ(escape_control("a\nerror: x\x1b[31m\t\r\x7f"), "a\\nerror: x\\x1b[31m\\t\\r\\x7f");
  EXPECT_EQ(escape_control("drone \xc3\xa9"), "drone \xc3\xa9");  // UTF-8 is kept
  // A JSON key with a newline and an escape sequence is quoted in the error path.
  const std::string file = write_file("key.json", "{ \"na\\nerror: forged\\u001b[2J\": 1 }");
  const auto r = run_cli("analyze " + file);
  expect_one_error_line(r, 3, "na\\nerror: forged\\x1b[2J");
  EXPECT_EQ(r.err.find('\x1b'), std::string::npos);
  // And a word on the command line.
  const auto word = run_cli("simulate --drones-out \"$(printf '1\\nerror: forged')\"");
  expect_one_error_line(word, 2, "1\\nerror: forged");
  // A library user's scenario name (the parser refuses control characters) is escaped on print.
  Scenario s = paper_scenario();
  s.name = "x\nerror: y";
  SimulationOptions o;
  o.t_end = 0.1;
  std::ostringstream text;
  print_summary(text, simulate(s, o));
  EXPECT_NE(text.str().find("scenario: x\\nerror: y ("), std::string::npos) << text.str();
}

TEST(Interrupt, OutsideAGuardSigintSaysInterruptedAndExits130) {
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::dup2(pipe_fds[1], STDERR_FILENO);
    exit_on_interrupt();
    ::raise(SIGINT);
    ::_exit(0);  // not reached
  }
  ::close(pipe_fds[1]);
  std::string err;
  char buffer[256];
  for (ssize_t n; (n = ::read(pipe_fds[0], buffer, sizeof buffer)) > 0;) err.append(buffer, static_cast<std::size_t>(n));
  ::close(pipe_fds[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_EQ(err, "error: interrupted\n");
}

// ------------------------------------------------------------------ progress

std::string read_back(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string text;
  char buffer[512];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, f)) > 0;) text.append(buffer, n);
  return text;
}

TEST(Progress, ALogGetsNothingFromAShortRunUnlessAsked) {
  std::FILE* f = std::tmpfile();
  {
    ProgressReporter p(ProgressMode::automatic, "simulate", "s", f, /*terminal=*/0);
    for (int k = 0; k <= 100; ++k) p.update(k, 100);
  }
  EXPECT_EQ(read_back(f), "");
  std::fclose(f);

  f = std::tmpfile();
  {
    ProgressReporter p(ProgressMode::always, "sweep", "points", f, 0);
    for (int k = 1; k <= 100; ++k) p.update(k, 100);
  }
  const std::string text = read_back(f);
  std::fclose(f);
  // The first update, then nothing for 5 s, then the last line at the end.
  EXPECT_EQ(text.rfind("progress: sweep: 1 / 100 points (1 %), elapsed ", 0), 0u) << text;
  EXPECT_NE(text.find("\nprogress: sweep: 100 / 100 points (100 %), elapsed "), std::string::npos) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 2) << text;

  f = std::tmpfile();
  {
    ProgressReporter p(ProgressMode::never, "sweep", "points", f, 1);
    EXPECT_FALSE(p.callback());
    p.update(1, 2);
  }
  EXPECT_EQ(read_back(f), "");
  std::fclose(f);
}

TEST(Progress, ATerminalGetsOneLineRewrittenAndErased) {
  std::FILE* f = std::tmpfile();
  {
    ProgressReporter p(ProgressMode::automatic, "montecarlo", "samples", f, /*terminal=*/1);
    p.update(5, 10);
  }
  const std::string text = read_back(f);
  std::fclose(f);
  EXPECT_EQ(text.rfind("\rmontecarlo: 5 / 10 samples (50 %), elapsed ", 0), 0u) << text;
  EXPECT_EQ(text.find('\n'), std::string::npos);
  EXPECT_EQ(text.substr(text.size() - 4), "\r\033[K");  // erased at the end
}

TEST(ProgressCli, FlagsOfTheLongCommands) {
  const auto on = run_cli("simulate --t-end 1 --progress");
  EXPECT_EQ(on.exit_code, 0) << on.err;
  EXPECT_EQ(on.err.rfind("progress: simulate: ", 0), 0u) << on.err;
  EXPECT_NE(on.err.find("progress: simulate: 1 / 1 s (100 %)"), std::string::npos) << on.err;
  const auto quiet = run_cli("simulate --t-end 1");
  EXPECT_EQ(quiet.err, "");
  EXPECT_EQ(run_cli("sweep --param w --from 0 --to 1 --count 3 --progress").err.rfind("progress: sweep: ", 0), 0u);
  EXPECT_EQ(run_cli("montecarlo --samples 3 --progress").err.rfind("progress: montecarlo: ", 0), 0u);
  EXPECT_EQ(run_cli("robust --progress").err.rfind("progress: robust: W_i: ", 0), 0u);
  EXPECT_EQ(run_cli("robust --no-progress").err, "");
  EXPECT_EQ(run_cli("robust --progress --no-progress").exit_code, 2);
}

}  // namespace
}  // namespace formpursuit
