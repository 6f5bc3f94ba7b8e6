// `sweep` through the binary on the batch engine: the appended --out, Ctrl-C (exit 130 with
// every finished point), --resume, and MPI ranks (the library calls are in batch_test.cpp).

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "formpursuit/batch/sweep.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using test::slurp;

std::string tmp(const std::string& tag) {
  return "/tmp/formpursuit-sweep-batch-" + std::to_string(::getpid()) + "-" + tag + ".csv";
}

/// The output with the CSV's name replaced, so that runs into different files compare.
std::string without(const std::string& text, const std::string& name) {
  std::string s = text;
  for (std::size_t at; (at = s.find(name)) != std::string::npos;) s.replace(at, name.size(), "FILE");
  return s;
}

TEST(SweepBatchCli, ResumeCompletesAFileCutMidRowAndPrintsTheWholeTable) {
  const std::string full = tmp("full"), cut = tmp("cut");
  const std::string args = "sweep --param mu_theta --from 0 --to 2 --count 21 --out ";
  const auto a = test::run_cli(args + full);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const std::string bytes = slurp(full);
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() * 2 / 3);
  std::filesystem::copy_file(full + ".digest", cut + ".digest", std::filesystem::copy_options::overwrite_existing);
  const auto b = test::run_cli(args + cut + " --resume");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(slurp(cut), bytes);
  EXPECT_EQ(without(b.out, cut), without(a.out, full));
  const auto none = test::run_cli("sweep --param w --from 0 --to 1 --count 2 --resume");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_EQ(none.err, "error: --resume needs --out FILE (the file to complete)\n");
  const auto other = test::run_cli("sweep --param mu_theta --from 0 --to 3 --count 21 --resume --out " + cut);
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_NE(other.err.find("expected the value"), std::string::npos) << other.err;
  std::filesystem::remove(full);
  std::filesystem::remove(cut);
  std::filesystem::remove(full + ".digest");
  std::filesystem::remove(cut + ".digest");
}

TEST(SweepBatchCli, InterruptKeepsEveryFinishedPointAndExits130) {
  const std::string path = tmp("sigint");
  std::filesystem::remove(path);
  // A simulated point takes ~2 ms: a 400-point run (0.7 s) can end within a few polls of the
  // file, before the signal; 100,000 points (minutes) cannot. SIGINT once two points are in the file (see
  // the Monte Carlo test for why not earlier), `timeout` bounds a lost signal.
  const std::string cmd = "timeout -k 10 300 sh -c '" + std::string(FORMPURSUIT_BINARY) +
                          " sweep --param w_3 --from -3 --to 6 --count 100000 --simulate --out " + path +
                          " >/dev/null 2>" + path + ".err & pid=$!; i=0; while [ $i -lt 1200 ]; do"
                          " [ \"$(wc -l 2>/dev/null < " + path + " || echo 0)\" -ge 3 ] && break;"
                          " sleep 0.1; i=$((i+1)); done; kill -INT $pid; wait $pid'";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const std::string text = slurp(path), err = slurp(path + ".err");
  EXPECT_NE(err.find("of 100000 points; " + path + " holds every finished row"), std::string::npos) << err;
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  const auto rows = static_cast<std::uint64_t>(std::count(text.begin(), text.end(), '\n') - 1);
  ASSERT_GT(rows, 0u);
  ASSERT_LT(rows, 100000u);
  const SweepEvaluator ev(paper_scenario(), SweepSpec{"w_3", -3.0, 6.0, 100000, true});
  std::string expected = ev.header();
  for (std::uint64_t k = 0; k < rows; ++k) expected += ev.row(ev.evaluate(k));
  EXPECT_EQ(text, expected);
  std::filesystem::remove(path);
  std::filesystem::remove(path + ".err");
}

TEST(SweepBatchMpi, ThreeRanksPrintAndWriteWhatOneProcessDoes) {
  if (std::system("command -v mpirun >/dev/null 2>&1") != 0) GTEST_SKIP() << "mpirun not installed";
  const std::string mpi = tmp("mpi"), serial = tmp("serial");
  const std::string args = " sweep --param w_3 --from -3 --to 6 --count 5 --simulate --out ";
  const std::string cmd = "timeout -k 10 300 mpirun --allow-run-as-root --oversubscribe -n 3 " +
                          std::string(FORMPURSUIT_BINARY) + args + mpi + " >" + mpi + ".log 2>&1";
  const int status = std::system(cmd.c_str());
  const std::string log = slurp(mpi + ".log");
  if (log.find("MPI: 3 ranks") == std::string::npos) GTEST_SKIP() << "built without MPI: " << log;
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << log;
  const auto one = test::run_cli(args + serial);
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_EQ(slurp(mpi), slurp(serial));
  std::string ranked = without(log, mpi);
  ranked.erase(ranked.find("MPI: 3 ranks x 1 thread\n"), std::string("MPI: 3 ranks x 1 thread\n").size());
  EXPECT_EQ(ranked, without(one.out, serial));
  for (const auto& f : {mpi, mpi + ".log", serial}) std::filesystem::remove(f);
}

}  // namespace
}  // namespace formpursuit
