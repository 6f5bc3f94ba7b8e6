// libFuzzer target: the scenario parser (model/scenario.cpp) on arbitrary bytes.
//
// A malformed scenario must end in a ScenarioError naming what is wrong (exit 3 in the CLI);
// any other exception, a crash, a hang or a sanitizer report is a finding. Built and run by
// scripts/fuzz (clang-14 with ASan + UBSan); docs/fuzzing.md says how long it has run.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string_view>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const formpursuit::Scenario s = formpursuit::parse_scenario(text, "fuzz");
    // A scenario that parses must be self-consistent: ids ascending, one index per id.
    for (std::size_t k = 0; k < s.drones.size(); ++k)
      if (s.index_of(s.drones[k].id) != static_cast<int>(k)) std::abort();
  } catch (const formpursuit::ScenarioError&) {
    // the expected outcome for a malformed file
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parse_scenario threw something other than ScenarioError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
