#include "test_util.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "formpursuit/batch/resume_file.hpp"

namespace formpursuit::test {

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

namespace {
void remove_with_digest(const std::string& path) {
  std::filesystem::remove(path);
  std::filesystem::remove(digest_path(path));
}
}  // namespace

TempFile::TempFile(const std::string& name)
    : path_("/tmp/formpursuit-test-" + std::to_string(::getpid()) + "-" + name) {
  remove_with_digest(path_);
}

TempFile::~TempFile() { remove_with_digest(path_); }

CommandResult run_cli(const std::string& args) {
  static int counter = 0;
  const std::string base = "/tmp/formpursuit-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const std::string cmd = std::string(FORMPURSUIT_BINARY) + " " + args + " >" + base + ".out 2>" + base + ".err";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return r;
}

void expect_one_error_line(const CommandResult& r, int code, const std::string& phrase) {
  EXPECT_EQ(r.exit_code, code) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(phrase), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

}  // namespace formpursuit::test
