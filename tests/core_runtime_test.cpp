// The core pieces the batch engine and the commands stand on: the appended output file, the
// one SIGINT guard and the one worker-thread mechanism.

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "formpursuit/core/interrupt.hpp"
#include "formpursuit/core/output_file.hpp"
#include "formpursuit/core/parallel.hpp"

namespace formpursuit {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// A per-process file name, removed when the test ends.
class TempFile {
 public:
  explicit TempFile(const std::string& tag)
      : path_("/tmp/formpursuit-core-test-" + std::to_string(::getpid()) + "-" + tag + ".txt") {
    std::filesystem::remove(path_);
  }
  ~TempFile() { std::filesystem::remove(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

TEST(AppendedFile, AppendsAndKeepsWhatTheFileHeld) {
  const TempFile file("append");
  {
    AppendedFile f(file.path(), AppendedFile::Mode::truncate);
    f.append("a\n");
    EXPECT_EQ(slurp(file.path()), "a\n");  // flushed at once
  }
  AppendedFile(file.path(), AppendedFile::Mode::append).append("b\n");
  EXPECT_EQ(slurp(file.path()), "a\nb\n");
  AppendedFile(file.path(), AppendedFile::Mode::truncate).append("c\n");
  EXPECT_EQ(slurp(file.path()), "c\n");
  EXPECT_THROW(AppendedFile("/nonexistent-dir/x.csv", AppendedFile::Mode::truncate), std::runtime_error);
}

TEST(InterruptGuard, SigintOnlySetsTheFlagWhileTheGuardLives) {
  {
    const InterruptGuard guard;
    EXPECT_FALSE(guard.cancelled());
    std::raise(SIGINT);
    EXPECT_TRUE(guard.cancelled());
  }
  const InterruptGuard next;
  EXPECT_FALSE(next.cancelled()) << "each guard starts uncancelled";
}

TEST(WorkerThreads, EveryStartedWorkerRunsAndRunWorkersJoinsThem) {
  std::atomic<int> runs{0};
  run_workers(3, [&] { ++runs; });
  EXPECT_EQ(runs.load(), 3);
  run_workers(1, [&] { ++runs; });  // one worker: the calling thread
  EXPECT_EQ(runs.load(), 4);
  WorkerThreads pool(2, [&] { ++runs; });
  EXPECT_EQ(pool.started(), 2u);
  pool.join();
  EXPECT_EQ(runs.load(), 6);
}

}  // namespace
}  // namespace formpursuit
