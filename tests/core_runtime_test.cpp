// The core pieces the batch engine and the commands stand on: the appended output file, the
// one SIGINT guard and the one worker-thread mechanism.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "formpursuit/core/interrupt.hpp"
#include "formpursuit/core/output_file.hpp"
#include "formpursuit/core/parallel.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using test::slurp;
using test::TempFile;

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

/// A fresh directory for one test, removed with what it holds.
class TempDir {
 public:
  explicit TempDir(const std::string& tag)
      : path_(std::filesystem::temp_directory_path() /
              ("formpursuit-core-test-" + std::to_string(::getpid()) + "-" + tag)) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// The old writer renamed its temporary file over whatever sat at the path: as root, over
// /dev/null itself. A FIFO stands in for a device here: it must stay a FIFO and get the text.
TEST(OutputFileRules, ANonRegularFileIsWrittenIntoNotReplaced) {
  const TempDir dir("fifo");
  const auto fifo = dir / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] { received = slurp(fifo.string()); });
  write_file_atomically(fifo.string(), "through the pipe\n");
  reader.join();
  EXPECT_EQ(received, "through the pipe\n");
  EXPECT_TRUE(std::filesystem::is_fifo(fifo));
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir / "")) ++entries;
  EXPECT_EQ(entries, 1u);  // no temporary file left beside it
}

TEST(OutputFileRules, ASymbolicLinkStaysALinkAndItsTargetIsReplaced) {
  const TempDir dir("link");
  const auto target = dir / "target.csv";
  const auto link = dir / "link.csv";
  std::ofstream(target) << "old\n";
  std::filesystem::create_symlink("target.csv", link);
  write_file_atomically(link.string(), "new\n");
  EXPECT_TRUE(std::filesystem::is_symlink(std::filesystem::symlink_status(link)));
  EXPECT_EQ(slurp(target.string()), "new\n");
}

// /dev/stdout and /proc/self/fd/N name an open descriptor: written into, never replaced (the
// magic link of a descriptor on a regular file would otherwise lead to a rename over it).
TEST(OutputFileRules, ADescriptorPathIsWrittenIntoTheDescriptor) {
  const TempDir dir("descriptor");
  const auto file = dir / "held.txt";
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ASSERT_GE(fd, 0);
  struct stat before {}, after {};
  ::fstat(fd, &before);
  write_file_atomically("/proc/self/fd/" + std::to_string(fd), "via the descriptor\n");
  ::close(fd);
  EXPECT_EQ(slurp(file.string()), "via the descriptor\n");
  ::stat(file.c_str(), &after);
  EXPECT_EQ(before.st_ino, after.st_ino);  // the same file, not a renamed one
}

TEST(OutputFileRules, ADashIsStandardOutputAndAFailedWriteThereIsAnError) {
  std::cout.flush();
  std::fflush(stdout);
  const int saved = ::dup(STDOUT_FILENO);
  const int full = ::open("/dev/full", O_WRONLY);
  ASSERT_GE(full, 0);
  ::dup2(full, STDOUT_FILENO);
  bool threw = false;
  try {
    write_file_atomically("-", "lost\n");
  } catch (const std::runtime_error& e) {
    threw = std::string(e.what()).find("cannot write standard output") != std::string::npos;
  }
  ::dup2(saved, STDOUT_FILENO);
  ::close(saved);
  ::close(full);
  std::cout.clear();
  std::clearerr(stdout);
  EXPECT_TRUE(threw);
}

// flock belongs to the open file description: a second open conflicts even in one process.
TEST(AppendedFile, ASecondRunOnTheSameFileIsRefusedAndTruncatesNothing) {
  const TempFile file("lock");
  AppendedFile first(file.path(), AppendedFile::Mode::truncate);
  first.append("row\n");
  try {
    AppendedFile second(file.path(), AppendedFile::Mode::truncate);
    FAIL() << "expected the lock to be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), file.path() + " is in use by another run");
  }
  EXPECT_EQ(slurp(file.path()), "row\n");
}

TEST(AppendedFile, TheLockEndsWithTheObject) {
  const TempFile file("unlock");
  { AppendedFile first(file.path(), AppendedFile::Mode::truncate); }
  EXPECT_NO_THROW(AppendedFile(file.path(), AppendedFile::Mode::append));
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
