#include "test_util.hpp"

#include <sys/wait.h>

#include <array>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace formpursuit::test {

namespace {
std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
}  // namespace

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
