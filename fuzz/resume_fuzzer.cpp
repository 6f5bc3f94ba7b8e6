// libFuzzer target: the --resume reader (batch/resume_file.cpp) on arbitrary bytes, read as an
// existing montecarlo CSV of the paper scenario (4 drones, the header montecarlo writes).
//
// A file that cannot be resumed must end in a UsageError naming the reason (exit 2 in the
// CLI); any other exception, a crash, a hang or a sanitizer report is a finding, and so is a
// result that contradicts itself (more bytes kept than given, a value count that is not two
// per row). Built and run by scripts/fuzz; docs/fuzzing.md says how long it has run.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "formpursuit/batch/resume_file.hpp"
#include "formpursuit/core/errors.hpp"

namespace {

const std::string kHeader =
    "sample,w_1,w_2,w_3,w_4,mu_eta,mu_theta,abscissa_1,abscissa_2,abscissa_3,abscissa_4,network_abscissa,stable\n";
constexpr std::size_t kColumns = 13, kNetworkColumn = 11;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  const formpursuit::RowParser parse = [](std::uint64_t k, std::string_view row, std::vector<double>& values) {
    return formpursuit::check_sample_row(kColumns, kNetworkColumn, k, row, values);
  };
  try {
    const formpursuit::ResumedRows r = formpursuit::read_resumed_stream(in, "fuzz.csv", kHeader, parse);
    if (r.valid_bytes > size || r.values.size() != 2 * r.rows) std::abort();
    if ((r.rows == 0) != r.first_row.empty()) std::abort();
  } catch (const formpursuit::UsageError&) {
    // the expected outcome for a file --resume refuses
  } catch (const std::exception& e) {
    std::fprintf(stderr, "read_resumed_stream threw something other than UsageError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
