#include "test_util.hpp"

#include <sys/wait.h>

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

}  // namespace formpursuit::test
