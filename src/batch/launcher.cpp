#include "formpursuit/batch/launcher.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "formpursuit/core/errors.hpp"

namespace formpursuit {
namespace {

/// The launcher variable that is set, or null.
const char* launcher_variable() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(name)) return name;
  return nullptr;
}

/// Where to look for the module, in order (see launcher_transport()).
std::vector<std::string> module_candidates() {
  std::vector<std::string> out;
  if (const char* path = std::getenv("FORMPURSUIT_MPI_MODULE"); path && *path) {
    out.emplace_back(path);
    return out;
  }
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&launcher_transport), &info) && info.dli_fname && info.dli_fname[0] == '/')
    out.push_back((std::filesystem::path(info.dli_fname).parent_path() / kLauncherModule).string());
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::string beside_exe = (exe.parent_path() / kLauncherModule).string();
    if (out.empty() || out.back() != beside_exe) out.push_back(beside_exe);
  }
  out.emplace_back(kLauncherModule);  // LD_LIBRARY_PATH, the run path, the system's folders
  return out;
}

struct Loaded {
  std::unique_ptr<LauncherTransport> transport;
  bool closed{false};
};

Loaded& loaded() {
  static Loaded state;
  return state;
}

std::mutex& load_mutex() {
  static std::mutex m;
  return m;
}

[[noreturn]] void refuse(const std::string& why) {
  const char* var = launcher_variable();
  throw std::runtime_error(std::string("this process runs under an MPI launcher (") +
                           (var ? std::string(var) + " is set" : std::string("FORMPURSUIT_MPI=1")) +
                           ") but the MPI module cannot be loaded: " + why +
                           "; set FORMPURSUIT_MPI=0 to run it as one process");
}

std::unique_ptr<LauncherTransport> open_module() {
  std::string tried;
  void* handle = nullptr;
  std::string path;
  for (const std::string& candidate : module_candidates()) {
    // RTLD_GLOBAL: OpenMPI's own plugins (mca components) resolve libmpi's symbols globally.
    handle = ::dlopen(candidate.c_str(), RTLD_NOW | RTLD_GLOBAL);
    if (handle) {
      path = candidate;
      break;
    }
    const char* err = ::dlerror();
    tried += (tried.empty() ? "" : "; ") + std::string(err ? err : candidate.c_str());
  }
  if (!handle) refuse(tried);
  using AbiFn = int (*)();
  using OpenFn = LauncherTransport* (*)();
  const auto abi = reinterpret_cast<AbiFn>(::dlsym(handle, "formpursuit_mpi_abi"));
  const auto open = reinterpret_cast<OpenFn>(::dlsym(handle, "formpursuit_mpi_open"));
  if (!abi || !open) refuse(path + " has no formpursuit_mpi_abi / formpursuit_mpi_open");
  if (abi() != kLauncherAbi)
    refuse(path + " is of another build (ABI " + std::to_string(abi()) + ", expected " + std::to_string(kLauncherAbi) + ")");
  std::unique_ptr<LauncherTransport> t(open());
  if (!t) refuse(path + ": MPI did not start");
  return t;  // the module stays loaded: its code runs until MPI_Finalize
}

}  // namespace

bool launched_by_mpi() {
  if (const char* v = std::getenv("FORMPURSUIT_MPI"); v && *v) {
    if (std::strcmp(v, "0") == 0) return false;
    if (std::strcmp(v, "1") == 0) return true;
  }
  return launcher_variable() != nullptr;
}

LauncherTransport* launcher_transport() {
  if (!launched_by_mpi()) return nullptr;
  const std::lock_guard<std::mutex> lock(load_mutex());
  Loaded& s = loaded();
  if (s.closed) throw std::runtime_error("the MPI transport was closed (MPI_Finalize): MPI cannot start again in this process");
  if (!s.transport) {
    s.transport = open_module();
    std::atexit(close_launcher_transport);
  }
  return s.transport.get();
}

void close_launcher_transport() {
  const std::lock_guard<std::mutex> lock(load_mutex());
  Loaded& s = loaded();
  if (s.transport) {
    s.transport.reset();  // the module's destructor: MPI_Finalize
    s.closed = true;
  }
}

int run_with_ranks(const std::function<int(ChunkTransport*)>& body) {
  LauncherTransport* ranks = launcher_transport();
  if (!ranks || ranks->size() <= 1) return body(nullptr);
  try {
    return body(ranks);
  } catch (const UsageError& e) {
    if (ranks->rank() == 0) std::cerr << "error: " << e.what() << std::endl;
    ranks->abort(2);
  } catch (const std::exception& e) {
    std::cerr << "error: rank " << ranks->rank() << ": " << e.what() << std::endl;
    ranks->abort(1);
  }
  return 1;  // not reached: abort() ends the job (GCC does not trust [[noreturn]] on a virtual call)
}

}  // namespace formpursuit
