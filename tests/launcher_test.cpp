// MPI on demand (batch/launcher.hpp): the executable links no MPI, a plain run loads none, and
// only a batch under a launcher loads the module libformpursuit_mpi.so (issue 15 item 3).

#include "formpursuit/batch/launcher.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include "test_util.hpp"

namespace formpursuit {
namespace {

using test::run_cli;

/// Sets (or, with nullopt, unsets) an environment variable for the object's lifetime.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, std::optional<std::string> value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) ::setenv(name, value->c_str(), 1);
    else ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_) ::setenv(name_, old_->c_str(), 1);
    else ::unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

/// Standard output of a shell command.
std::string shell_output(const std::string& cmd) {
  std::string out;
  if (FILE* p = ::popen(cmd.c_str(), "r")) {
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    ::pclose(p);
  }
  return out;
}

TEST(Launcher, TheLauncherIsRecognisedByItsVariablesAndTheExplicitOption) {
  const ScopedEnv a("OMPI_COMM_WORLD_SIZE", std::nullopt), b("PMI_SIZE", std::nullopt), c("PMIX_RANK", std::nullopt);
  {
    const ScopedEnv none("FORMPURSUIT_MPI", std::nullopt);
    EXPECT_FALSE(launched_by_mpi());
    EXPECT_EQ(launcher_transport(), nullptr);  // nothing loaded, nothing to load
    int calls = 0;
    EXPECT_EQ(run_with_ranks([&](ChunkTransport* t) {
                ++calls;
                EXPECT_EQ(t, nullptr);
                return 7;
              }),
              7);
    EXPECT_EQ(calls, 1);
  }
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"}) {
    const ScopedEnv set(var, "2");
    EXPECT_TRUE(launched_by_mpi()) << var;
    const ScopedEnv off("FORMPURSUIT_MPI", "0");
    EXPECT_FALSE(launched_by_mpi()) << var;
  }
  const ScopedEnv on("FORMPURSUIT_MPI", "1");
  EXPECT_TRUE(launched_by_mpi());
}

TEST(Launcher, AMissingModuleUnderALauncherIsAClearError) {
  const ScopedEnv var("OMPI_COMM_WORLD_SIZE", "2"), module("FORMPURSUIT_MPI_MODULE", "/nonexistent/libformpursuit_mpi.so");
  const ScopedEnv none("FORMPURSUIT_MPI", std::nullopt);
  try {
    (void)launcher_transport();
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("this process runs under an MPI launcher (OMPI_COMM_WORLD_SIZE is set) but the MPI module cannot "
                        "be loaded: /nonexistent/libformpursuit_mpi.so"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("set FORMPURSUIT_MPI=0 to run it as one process"), std::string::npos) << what;
  }
}

TEST(LauncherCli, OnlyABatchUnderALauncherLoadsTheModule) {
  // A launcher's variable with a module that cannot be loaded: the commands that never ask
  // for ranks run as always (they do not even look for it); a batch names the problem, exit 1.
  const ScopedEnv var("OMPI_COMM_WORLD_SIZE", "2"), module("FORMPURSUIT_MPI_MODULE", "/nonexistent/libformpursuit_mpi.so");
  const ScopedEnv none("FORMPURSUIT_MPI", std::nullopt);
  EXPECT_EQ(run_cli("--version").exit_code, 0);
  EXPECT_EQ(run_cli("analyze").exit_code, 0);
  EXPECT_EQ(run_cli("simulate --t-end 0.5").exit_code, 0);
  const auto batch = run_cli("montecarlo --samples 10");
  EXPECT_EQ(batch.exit_code, 1) << batch.err;
  EXPECT_NE(batch.err.find("error: this process runs under an MPI launcher (OMPI_COMM_WORLD_SIZE is set) but the MPI "
                           "module cannot be loaded"),
            std::string::npos)
      << batch.err;
  EXPECT_TRUE(batch.out.empty()) << batch.out;
  const ScopedEnv off("FORMPURSUIT_MPI", "0");
  EXPECT_EQ(run_cli("montecarlo --samples 10").exit_code, 0);
  EXPECT_EQ(run_cli("sweep --param w --from 0 --to 1 --count 2").exit_code, 0);
}

TEST(LauncherCli, TheExecutableLinksNoMpi) {
  if (std::system("command -v ldd >/dev/null 2>&1") != 0) GTEST_SKIP() << "no ldd";
  const std::string libs = shell_output("ldd " + std::string(FORMPURSUIT_BINARY));
  ASSERT_NE(libs.find("libc.so"), std::string::npos) << libs;
  EXPECT_EQ(libs.find("libmpi"), std::string::npos) << libs;
  EXPECT_EQ(libs.find("libopen-pal"), std::string::npos) << libs;
  // LD_DEBUG=files lists every object the dynamic loader opens, dlopen included: analyze
  // under a launcher's variable opens nothing of MPI.
  const std::string opened =
      shell_output("OMPI_COMM_WORLD_SIZE=2 LD_DEBUG=files " + std::string(FORMPURSUIT_BINARY) + " analyze 2>&1 >/dev/null");
  ASSERT_NE(opened.find("libc.so"), std::string::npos) << opened.substr(0, 2000);
  EXPECT_EQ(opened.find("libmpi"), std::string::npos);
  EXPECT_EQ(opened.find("libformpursuit_mpi"), std::string::npos);
}

TEST(LauncherCli, TheModuleSitsNextToTheExecutableWhenMpiWasFound) {
  const auto module = std::filesystem::path(FORMPURSUIT_BINARY).parent_path() / kLauncherModule;
  if (!std::filesystem::exists(module)) GTEST_SKIP() << "built without MPI: no " << module;
  const std::string libs = shell_output("ldd " + module.string());
  EXPECT_NE(libs.find("libmpi"), std::string::npos) << libs;  // the one binary that links it
}

}  // namespace
}  // namespace formpursuit
