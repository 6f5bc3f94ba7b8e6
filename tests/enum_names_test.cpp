// core/enum_names: every table round-trips (name -> value -> name), has distinct names, and is
// what the library's to_string prints, so `--help`, messages and JSON share one spelling.

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "formpursuit/core/enum_names.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/loop/layout.hpp"
#include "formpursuit/ode/integrate.hpp"
#include "formpursuit/run/simulation.hpp"

namespace formpursuit {
namespace {

template <class E>
void expect_table_round_trips() {
  std::set<std::string> seen;
  for (const std::string& name : enum_names<E>()) {
    EXPECT_TRUE(seen.insert(name).second) << "duplicate name " << name;
    const auto value = parse_enum<E>(name);
    ASSERT_TRUE(value.has_value()) << name;
    EXPECT_EQ(enum_name(*value), name);
    EXPECT_EQ(std::string(to_string(*value)), name);
  }
  EXPECT_FALSE(parse_enum<E>("no-such-name").has_value());
  EXPECT_FALSE(parse_enum<E>("").has_value());
}

TEST(EnumNames, EveryTableRoundTrips) {
  expect_table_round_trips<IntegrationMethod>();
  expect_table_round_trips<LinearSolverKind>();
  expect_table_round_trips<GeneratedGraph>();
  expect_table_round_trips<Coordinates>();
  expect_table_round_trips<Controller>();
  expect_table_round_trips<SimulationMethod>();
}

TEST(EnumNames, ChoicesListTheNamesInTableOrder) {
  EXPECT_EQ(enum_choices<IntegrationMethod>(), "bdf|adams");
  EXPECT_EQ(enum_choices<LinearSolverKind>(", "), "klu, gmres");
  EXPECT_EQ(enum_choices<GeneratedGraph>(), "window|lattice");
  EXPECT_EQ(enum_choices<SimulationMethod>(), "auto|expm|bdf|adams");
}

}  // namespace
}  // namespace formpursuit
