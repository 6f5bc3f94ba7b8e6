#include "formpursuit/io/system_export.hpp"

#include <unistd.h>

#include <system_error>
#include <vector>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/core/output_file.hpp"
#include "formpursuit/ode/integrate.hpp"

namespace formpursuit {

std::filesystem::path prepare_export_dir(const std::string& dir) {
  namespace fs = std::filesystem;
  if (dir.empty()) throw UsageError("--export-system: expected a directory, got ''");
  const fs::path path(dir);
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status)) throw UsageError("--export-system: '" + dir + "' exists and is not a directory");
  } else {
    fs::create_directories(path, ec);
    if (ec || !fs::is_directory(path))
      throw UsageError("--export-system: cannot create directory '" + dir + "'" + (ec ? ": " + ec.message() : ""));
  }
  if (::access(path.c_str(), W_OK | X_OK) != 0)
    throw UsageError("--export-system: directory '" + dir + "' is not writable");
  return path;
}


ExportInfo export_system(const Scenario& scenario, const ClosedLoopSystem& system, const SimulationOptions& o,
                         const std::filesystem::path& dir) {
  const SparseMatrixCSR& A = system.A();
  ExportInfo info;
  info.dim = system.dim();

  std::string entries;
  for (Eigen::Index r = 0; r < A.outerSize(); ++r)
    for (SparseMatrixCSR::InnerIterator it(A, r); it; ++it) {
      entries += std::to_string(r + 1) + " " + std::to_string(it.col() + 1) + " ";
      append_exact(entries, it.value());
      entries += "\n";
      ++info.nonzeros;
    }
  std::string mtx = "%%MatrixMarket matrix coordinate real general\n";
  mtx += "% formpursuit closed loop x' = A x: scenario " + escape_control(scenario.name) + ", coordinates " +
         std::string(to_string(o.coords)) + ", controller " + std::string(to_string(o.controller)) + "\n";
  mtx += std::to_string(info.dim) + " " + std::to_string(info.dim) + " " + std::to_string(info.nonzeros) + "\n";
  mtx += entries;
  write_file_atomically((dir / "A.mtx").string(), mtx);

  const Eigen::VectorXd x0 = system.initial_state();
  std::string x0_text;
  for (Eigen::Index i = 0; i < x0.size(); ++i) {
    append_exact(x0_text, x0[i]);
    x0_text += "\n";
  }
  write_file_atomically((dir / "x0.txt").string(), x0_text);

  const std::vector<double> times = output_times(o.t_end, o.dt);
  info.outputs = times.size();
  std::string times_text;
  for (double t : times) {
    append_exact(times_text, t);
    times_text += "\n";
  }
  write_file_atomically((dir / "times.txt").string(), times_text);

  const std::filesystem::path reference_path = dir / "reference.txt";
  if (info.dim <= kExportReferenceLimit) {
    std::string reference;
    auto exact = make_exact_integrator(A);
    exact->integrate(x0, times, [&](std::size_t, double, const Eigen::Ref<const Eigen::VectorXd>& x) {
      for (Eigen::Index i = 0; i < x.size(); ++i) {
        if (i > 0) reference += ' ';
        append_exact(reference, x[i]);
      }
      reference += '\n';
      return true;
    });
    write_file_atomically(reference_path.string(), reference);
    info.reference = true;
  } else {
    // No stale reference of an earlier, smaller export may stay beside the new A.
    std::error_code ec;
    std::filesystem::remove(reference_path, ec);
  }
  return info;
}

}  // namespace formpursuit
