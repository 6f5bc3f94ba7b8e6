// Tests of the scenario parser: the shipped scenarios parse to the documented values, and
// every class of invalid input is refused with a ScenarioError that names the JSON path
// of the offending value and says what was expected.

#include "formpursuit/model/scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "formpursuit/core/errors.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

namespace fs = std::filesystem;

const fs::path kSourceDir{FORMPURSUIT_SOURCE_DIR};
const fs::path kScenarioDir = kSourceDir / "data" / "scenarios";
const fs::path kInvalidDir = kSourceDir / "tests" / "data" / "invalid";

std::string read_file(const fs::path& path) { return test::slurp(path.string()); }

/// A temporary file removed at the end of the test.
struct TempFile {
  fs::path path;
  explicit TempFile(const std::string& name, const std::string& text)
      : path(fs::temp_directory_path() / ("formpursuit_scenario_test_" + name)) {
    std::ofstream(path, std::ios::binary) << text;
  }
  ~TempFile() {
    std::error_code ec;
    fs::remove(path, ec);
  }
};

/// The smallest valid scenario; every file in tests/data/invalid is this text with one defect.
constexpr const char* kMinimal = R"({
  "target": { "order": 1, "state0": [0, 0, 0, 1, 0, 0] },
  "drones": [
    { "id": 1, "k_nominal": 1, "sees_target": true, "p0": [0, 0, 0] },
    { "id": 2, "k_nominal": 2, "w": 0.5, "sees_target": false, "p0": [10, 0, 0],
      "formation": { "Phi": [[0, -1], [1, 0]], "phi": [[5, 0], [0, 5], [0, 0]], "h0": [1, 0] } }
  ],
  "edges": [ { "from": 1, "to": 2, "weight": 1 } ],
  "gains": { "mu_eta": 1, "mu_theta": 5 },
  "design": { "controller_poles": [-1, -2, -3], "observer_poles": [-1, -2, -3, -4, -5, -6] }
})";

/// kMinimal with `block` (e.g. `"initial": {...}`) added at the top level.
std::string minimal_with(const std::string& block) {
  std::string text = kMinimal;
  text.insert(text.rfind('}'), ",\n  " + block + "\n");
  return text;
}

/// The ScenarioError thrown by `parse`, or a test failure if none is thrown.
template <class Parse>
ScenarioError error_of(Parse parse) {
  try {
    parse();
  } catch (const ScenarioError& e) {
    return e;
  }
  ADD_FAILURE() << "no ScenarioError thrown";
  return ScenarioError("", "");
}

std::vector<double> real_parts(const PoleSpec& spec) {
  std::vector<double> out;
  for (const auto& p : spec.flat) out.push_back(p.real());
  return out;
}

// ------------------------------------------------------------------ shipped scenarios

TEST(ScenarioPaper, MatchesModelSection7) {
  const Scenario s = paper_scenario();
  EXPECT_EQ(s.name, "paper-sec4");
  ASSERT_EQ(s.drones.size(), 4u);
  const std::vector<Eigen::Vector3d> p0 = {{0, 0, 350}, {97, 0, 154}, {15, 0, 200}, {80, 0, 350}};
  const std::vector<Eigen::Vector3d> h0 = {{0, 0, 100}, {-100, 0, 0}, {0, 0, -100}, {100, 0, 0}};
  Eigen::Matrix3d Phi;
  Phi << 0, 0, -0.5, 0, 0, 0, 0.5, 0, 0;
  for (int i = 0; i < 4; ++i) {
    const Drone& d = s.drones[static_cast<std::size_t>(i)];
    SCOPED_TRACE(d.json_path());
    EXPECT_EQ(d.id, i + 1);
    EXPECT_EQ(d.file_index, i);
    EXPECT_EQ(d.k_nominal, i + 1.0);
    EXPECT_EQ(d.w, 0.5);
    EXPECT_EQ(d.sees_target, i == 0);
    EXPECT_EQ(d.p0, p0[static_cast<std::size_t>(i)]);
    EXPECT_EQ(d.v0, Eigen::Vector3d::Zero());
    EXPECT_EQ(d.formation.Phi, Eigen::MatrixXd(Phi));
    EXPECT_EQ(d.formation.phi, Eigen::MatrixXd(Eigen::Matrix3d::Identity()));
    EXPECT_EQ(d.formation.h0, Eigen::VectorXd(h0[static_cast<std::size_t>(i)]));
    EXPECT_FALSE(d.design.has_value());
  }
  EXPECT_EQ(s.target.order, 1);
  EXPECT_EQ(s.target_dim(), 6);
  Eigen::VectorXd state0(6);
  state0 << 100, 0, 300, 0, 10, 0;
  EXPECT_EQ(s.target.state0, state0);
}

TEST(ScenarioPaper, GraphGainsPolesAndSettingsMatchModelSection7) {
  const Scenario s = paper_scenario();
  const std::vector<std::pair<int, int>> expected_edges = {{1, 2}, {4, 2}, {1, 3}, {3, 4}};
  ASSERT_EQ(s.edges.size(), expected_edges.size());
  for (std::size_t k = 0; k < s.edges.size(); ++k) {
    EXPECT_EQ(s.edges[k].from, expected_edges[k].first);
    EXPECT_EQ(s.edges[k].to, expected_edges[k].second);
    EXPECT_EQ(s.edges[k].weight, 1.0);
  }
  EXPECT_EQ(s.gains.mu_eta, 3.0);
  EXPECT_EQ(s.gains.mu_theta, 20.0);
  ASSERT_FALSE(s.design.controller_poles.per_axis);
  ASSERT_EQ(s.design.controller_poles.size(), 18u);
  ASSERT_EQ(s.design.observer_poles.size(), 6u);
  for (std::size_t k = 0; k < 18; ++k) {
    EXPECT_NEAR(s.design.controller_poles.flat[k].real(), -0.5 - 0.1 * static_cast<double>(k), 1e-12);
    EXPECT_EQ(s.design.controller_poles.flat[k].imag(), 0.0);
  }
  EXPECT_EQ(real_parts(s.design.observer_poles), (std::vector<double>{-1, -2, -2.5, -3, -3.5, -4}));
  EXPECT_EQ(&s.design_for(2), &s.design);
  EXPECT_TRUE(s.eta.per_drone.empty() && s.theta.per_drone.empty() && s.z.per_drone.empty());
  EXPECT_EQ(s.z.value(3, 18), Eigen::VectorXd::Zero(18));
  EXPECT_EQ(s.simulation.t_end, 60.0);
  EXPECT_EQ(s.simulation.dt, 0.05);
  EXPECT_EQ(s.simulation.rtol, 1e-10);
  EXPECT_EQ(s.simulation.atol, 1e-10);
}

TEST(ScenarioPaper, EmbeddedTextIsByteIdenticalToDataFile) {
  EXPECT_EQ(embedded_paper_scenario(), read_file(kScenarioDir / "paper-sec4.json"));
}

TEST(ScenarioPaper, LoadingTheDataFileEqualsTheEmbeddedScenario) {
  const Scenario from_file = load_scenario((kScenarioDir / "paper-sec4.json").string());
  const Scenario embedded = paper_scenario();
  ASSERT_EQ(from_file.drones.size(), embedded.drones.size());
  for (std::size_t i = 0; i < embedded.drones.size(); ++i) EXPECT_EQ(from_file.drones[i].p0, embedded.drones[i].p0);
  EXPECT_EQ(from_file.name, embedded.name);
}

TEST(ScenarioSwarm6, ParsesSortedByIdWithFileIndices) {
  const Scenario s = load_scenario((kScenarioDir / "swarm-6.json").string());
  EXPECT_EQ(s.name, "swarm-6");
  ASSERT_EQ(s.drones.size(), 6u);
  const std::vector<int> file_index = {4, 5, 0, 1, 2, 3};  // ids 3, 4, 5, 6, 1, 2 in the file
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(s.drones[i].id, static_cast<int>(i) + 1);
    EXPECT_EQ(s.drones[i].file_index, file_index[i]);
    EXPECT_EQ(s.index_of(static_cast<int>(i) + 1), static_cast<int>(i));
  }
  EXPECT_EQ(s.index_of(7), -1);
  EXPECT_EQ(s.drones[4].json_path(), "drones[2] (id 5)");
}

TEST(ScenarioSwarm6, HasTheAdvertisedStructure) {
  const Scenario s = load_scenario((kScenarioDir / "swarm-6.json").string());
  EXPECT_EQ(s.target.order, 2);
  EXPECT_EQ(s.target.state0.size(), 9);
  EXPECT_EQ(std::count_if(s.drones.begin(), s.drones.end(), [](const Drone& d) { return d.sees_target; }), 2);
  EXPECT_TRUE(s.drones[0].sees_target && s.drones[1].sees_target);
  std::set<double> weights;
  for (const Edge& e : s.edges) weights.insert(e.weight);
  EXPECT_TRUE(weights.count(0.5) && weights.count(2.0));
  for (const Drone& d : s.drones) {
    SCOPED_TRACE(d.json_path());
    EXPECT_LT(std::abs(d.w), d.k_nominal / 2);
    EXPECT_EQ(d.formation.phi.rows(), 3);
  }
  const Drone& rigid = s.drones[5];  // id 6: no formation, its own design block
  EXPECT_EQ(rigid.formation.order(), 0);
  EXPECT_EQ(rigid.formation.Phi.size(), 0);
  EXPECT_EQ(rigid.formation.phi.cols(), 0);
  ASSERT_TRUE(rigid.design.has_value());
  EXPECT_EQ(&s.design_for(5), &*rigid.design);
  EXPECT_EQ(rigid.design->controller_poles.size(), 15u);
  EXPECT_EQ(rigid.design->observer_poles.size(), 6u);
  EXPECT_EQ(s.design.controller_poles.size(), 21u);
  EXPECT_EQ(s.drones[0].formation.order(), 2);
  EXPECT_EQ(s.drones[1].formation.order(), 3);
}

// Distinct across controller and observer too: a pole in both lists would be a repeated
// eigenvalue of Abar_ci(0), which eigen-solvers recover far less accurately.
TEST(ScenarioSwarm6, PolesAreRealDistinctAndWithinTheAdvertisedRange) {
  const Scenario s = load_scenario((kScenarioDir / "swarm-6.json").string());
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    const DesignSpec& design = s.design_for(i);
    std::vector<double> all = real_parts(design.controller_poles);
    const std::vector<double> observer = real_parts(design.observer_poles);
    all.insert(all.end(), observer.begin(), observer.end());
    EXPECT_EQ(std::set<double>(all.begin(), all.end()).size(), all.size()) << "drone index " << i;
    for (const PoleSpec* spec : {&design.controller_poles, &design.observer_poles}) {
      for (const auto& p : spec->flat) {
        EXPECT_EQ(p.imag(), 0.0);
        EXPECT_GE(p.real(), -3.0);
        EXPECT_LE(p.real(), -0.4);
      }
    }
  }
}

TEST(ScenarioFiles, EveryShippedScenarioParses) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator(kScenarioDir)) {
    if (entry.path().extension() != ".json") continue;
    SCOPED_TRACE(entry.path().string());
    EXPECT_NO_THROW(load_scenario(entry.path().string()));
    ++count;
  }
  EXPECT_GE(count, 2);
}

// ------------------------------------------------------------------ accepted inputs and defaults

TEST(ScenarioParse, MinimalScenarioGetsDocumentedDefaults) {
  const Scenario s = parse_scenario(kMinimal);
  EXPECT_EQ(s.name, "scenario");
  const Drone& seer = s.drones[0];
  EXPECT_EQ(seer.w, 0.0);
  EXPECT_EQ(seer.v0, Eigen::Vector3d::Zero());
  EXPECT_EQ(seer.formation.Phi.rows(), 0);
  EXPECT_EQ(seer.formation.Phi.cols(), 0);
  EXPECT_EQ(seer.formation.phi.rows(), 3);
  EXPECT_EQ(seer.formation.phi.cols(), 0);
  EXPECT_EQ(seer.formation.h0.size(), 0);
  EXPECT_EQ(s.eta.fill, 0.0);
  EXPECT_EQ(s.theta.value(1, 6), Eigen::VectorXd::Zero(6));
  const SimulationSettings defaults;
  EXPECT_EQ(s.simulation.t_end, defaults.t_end);
  EXPECT_EQ(s.simulation.dt, defaults.dt);
  EXPECT_EQ(s.simulation.rtol, defaults.rtol);
  EXPECT_EQ(s.simulation.atol, defaults.atol);
}

TEST(ScenarioParse, NameDefaultsToTheFileStem) {
  const TempFile file("unnamed-run.json", kMinimal);
  EXPECT_EQ(load_scenario(file.path.string()).name, "formpursuit_scenario_test_unnamed-run");
  EXPECT_EQ(parse_scenario(kMinimal, "dir/other.json").name, "other");
}

TEST(ScenarioParse, LineAndBlockCommentsAreAccepted) {
  const std::string text = "// leading comment\n/* block\n comment */\n" + std::string(kMinimal) + "\n// trailer\n";
  EXPECT_NO_THROW(parse_scenario(text));
}

TEST(ScenarioParse, IntegralFloatIdIsAccepted) {
  std::string text = kMinimal;
  text.replace(text.find("\"id\": 2"), 7, "\"id\": 2.0");
  EXPECT_EQ(parse_scenario(text).drones[1].id, 2);
}

TEST(ScenarioParse, DronesAreSortedByIdAndInitialValuesFollowThem) {
  std::string text = minimal_with(R"("initial": { "eta": [[1, 1, 1], [2, 2, 2]], "theta": 7, "z": [[5], [6, 6]] })");
  text.replace(text.find("\"id\": 1"), 7, "\"id\": 9");  // the seer is now drones[0] (id 9)
  text.replace(text.find("\"from\": 1"), 9, "\"from\": 9");
  const Scenario s = parse_scenario(text);
  ASSERT_EQ(s.drones[0].id, 2);
  EXPECT_EQ(s.drones[0].file_index, 1);
  EXPECT_EQ(s.drones[1].id, 9);
  EXPECT_EQ(s.eta.value(0, 3), Eigen::VectorXd::Constant(3, 2.0));  // id 2 was the second entry
  EXPECT_EQ(s.eta.value(1, 3), Eigen::VectorXd::Constant(3, 1.0));
  EXPECT_EQ(s.theta.value(0, 6), Eigen::VectorXd::Constant(6, 7.0));
  EXPECT_EQ(s.z.per_drone[0].size(), 2);  // z lengths are the design stage's to check
  EXPECT_EQ(s.z.per_drone[1].size(), 1);
}

TEST(ScenarioParse, InitialValueOfWrongSizeNamesItsEntry) {
  const Scenario s = parse_scenario(minimal_with(R"("initial": { "z": [[0, 0], [0, 0, 0]] })"));
  const ScenarioError e = error_of([&] { (void)s.z.value(1, 18); });
  EXPECT_EQ(e.path(), "initial.z[1] (id 2)");
  EXPECT_NE(std::string(e.what()).find("expected 18 entries"), std::string::npos) << e.what();
}

TEST(ScenarioParse, ConjugatePairsAndPerAxisPolesAreAccepted) {
  std::string text = kMinimal;
  const std::string flat = R"("controller_poles": [-1, -2, -3])";
  text.replace(text.find(flat), flat.size(),
               R"("controller_poles": { "x": [{"re": -1, "im": 2}, -3, {"re": -1, "im": -2}],
                                        "y": [-1], "z": [{"re": -2, "im": 0}] })");
  const Scenario s = parse_scenario(text);
  const PoleSpec& poles = s.design.controller_poles;
  ASSERT_TRUE(poles.per_axis);
  EXPECT_EQ(poles.size(), 5u);
  EXPECT_EQ(poles.axes[0][0], std::complex<double>(-1, 2));
  EXPECT_EQ(poles.axes[0][2], std::complex<double>(-1, -2));
  EXPECT_EQ(poles.axes[2][0], std::complex<double>(-2, 0));
}

TEST(ScenarioParse, NamesWithControlCharactersAreRefused) {
  // A newline or an escape in the name would let a crafted file forge an `error:` line.
  for (const std::string bad : {"a\\nerror: fake", "\\u001b[31mred", "tab\\there"}) {
    const ScenarioError e = error_of([&] { (void)parse_scenario(minimal_with("\"name\": \"" + bad + "\"")); });
    EXPECT_EQ(e.path(), "name");
    EXPECT_NE(std::string(e.what()).find("control characters"), std::string::npos) << e.what();
  }
  EXPECT_EQ(parse_scenario(kMinimal, "dir/we\nird.json").name, "we?ird");
  EXPECT_EQ(parse_scenario(minimal_with(R"("name": "ok name")")).name, "ok name");
}

TEST(ScenarioParse, ALongStringValueIsQuotedWithoutCuttingACharacter) {
  // Found by scenario_fuzzer: the "got ..." part cut a string after 29 bytes, inside a
  // two-byte UTF-8 character, and dumping the cut string threw a json type_error instead of
  // the ScenarioError. Byte 28 here is the lead byte of "\u00fc" (0xC3 0xBC).
  const std::string text = "\"" + std::string(28, 'a') + "\xC3\xBC" + std::string(10, 'b') + "\"";
  const ScenarioError e = error_of([&] { (void)parse_scenario(text); });
  const std::string what = e.what();
  EXPECT_NE(what.find("the string \"" + std::string(28, 'a') + "...\""), std::string::npos) << what;
}

TEST(ScenarioParse, IdsAboveTheIntRangeNameTheLimit) {
  std::string text = kMinimal;
  text.replace(text.find(R"("id": 2,)"), 8, R"("id": 2147483648,)");
  const ScenarioError e = error_of([&] { (void)parse_scenario(text); });
  EXPECT_NE(std::string(e.what()).find("of at most 2147483647, got 2147483648"), std::string::npos) << e.what();
}

TEST(ScenarioParse, ADroneDesignBlockMayGiveOnlyOneList) {
  // A drone whose minimal polynomial differs needs only its own controller poles; the list it
  // leaves out is the top-level block's, exactly as if it had been copied into the file.
  std::string only_controller = kMinimal, both = kMinimal;
  const std::string own = R"("design": {"controller_poles": [-7, -8]},)";
  const std::string copied = R"("design": {"controller_poles": [-7, -8], "observer_poles": [-1, -2, -3, -4, -5, -6]},)";
  const std::string anchor = R"("id": 2,)";
  only_controller.replace(only_controller.find(anchor), anchor.size(), anchor + own);
  both.replace(both.find(anchor), anchor.size(), anchor + copied);
  const Scenario a = parse_scenario(only_controller), b = parse_scenario(both);
  const std::size_t i = static_cast<std::size_t>(a.index_of(2));
  ASSERT_TRUE(a.drones[i].design.has_value());
  EXPECT_EQ(a.drones[i].design->controller_poles.flat, b.drones[i].design->controller_poles.flat);
  EXPECT_EQ(a.drones[i].design->observer_poles.flat, a.design.observer_poles.flat);
  EXPECT_EQ(a.drones[i].design->observer_poles.flat, b.drones[i].design->observer_poles.flat);
  EXPECT_FALSE(a.drones[static_cast<std::size_t>(a.index_of(1))].design.has_value());  // no block: the global one
}

TEST(ScenarioParse, PoleCountsAreLeftToTheDesignStage) {
  // kMinimal's 3 controller poles are too few for any drone; parsing must still succeed.
  EXPECT_EQ(parse_scenario(kMinimal).design.controller_poles.size(), 3u);
}

TEST(ScenarioParse, TargetOrderAboveTheLimitIsRefused) {
  std::string text = kMinimal;
  text.replace(text.find("\"order\": 1"), 10, "\"order\": 21");
  const ScenarioError e = error_of([&] { (void)parse_scenario(text); });
  EXPECT_EQ(e.path(), "target.order");
  EXPECT_NE(std::string(e.what()).find("expected an order <= 20, got 21"), std::string::npos) << e.what();
}

TEST(ScenarioParse, TEndBelowTheDefaultDtBlamesTEnd) {
  const ScenarioError e = error_of([] { (void)parse_scenario(minimal_with(R"("simulation": { "t_end": 0.01 })")); });
  EXPECT_EQ(e.path(), "simulation.t_end");
  EXPECT_NE(std::string(e.what()).find("expected t_end >= dt (0.05, the default), got 0.01"), std::string::npos)
      << e.what();
}

TEST(ScenarioParse, EmptyFormationStateIsRefusedWithTheFix) {
  std::string text = kMinimal;
  const std::string formation = R"("formation": { "Phi": [[0, -1], [1, 0]], "phi": [[5, 0], [0, 5], [0, 0]], "h0": [1, 0] })";
  text.replace(text.find(formation), formation.size(), R"("formation": { "Phi": [], "phi": [], "h0": [] })");
  const ScenarioError e = error_of([&] { (void)parse_scenario(text); });
  EXPECT_EQ(e.path(), "drones[1] (id 2).formation.h0");
  EXPECT_NE(std::string(e.what()).find("omit \"formation\" for a drone without formation"), std::string::npos)
      << e.what();
}

// ------------------------------------------------------------------ file-level errors

TEST(ScenarioFileErrors, UnreadableFileNamesThePathAndTheReason) {
  const std::string path = (kInvalidDir / "does-not-exist.json").string();
  const ScenarioError e = error_of([&] { (void)load_scenario(path); });
  EXPECT_EQ(e.path(), "");
  const std::string what = e.what();
  EXPECT_NE(what.find(path), std::string::npos) << what;
  EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
}

TEST(ScenarioFileErrors, DirectoryIsRefused) {
  const ScenarioError e = error_of([&] { (void)load_scenario(kInvalidDir.string()); });
  EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
}

TEST(ScenarioFileErrors, EmptyFileIsRefusedAsEmpty) {
  const TempFile file("empty.json", "");
  const ScenarioError e = error_of([&] { (void)load_scenario(file.path.string()); });
  const std::string what = e.what();
  EXPECT_NE(what.find(file.path.string()), std::string::npos) << what;
  EXPECT_NE(what.find("the file is empty"), std::string::npos) << what;
  const ScenarioError blank = error_of([] { (void)parse_scenario(" \n\t\n", "blank.json"); });
  EXPECT_NE(std::string(blank.what()).find("blank.json: the file is empty"), std::string::npos) << blank.what();
}

TEST(ScenarioFileErrors, NotJsonGivesTheParserPosition) {
  const std::string path = (kInvalidDir / "not-json.json").string();
  const ScenarioError e = error_of([&] { (void)load_scenario(path); });
  EXPECT_EQ(e.path(), "");
  const std::string what = e.what();
  EXPECT_EQ(what.rfind(path + ": not valid JSON (byte ", 0), 0u) << what;
  EXPECT_NE(what.find("line 6"), std::string::npos) << what;
}

TEST(ScenarioFileErrors, TopLevelArrayIsRefused) {
  const ScenarioError e = error_of([] { (void)parse_scenario("[1, 2]", "list.json"); });
  EXPECT_STREQ(e.what(), "list.json: expected a JSON object at the top level, got an array of 2 entries");
}

// ------------------------------------------------------------------ one defect per file

struct InvalidCase {
  const char* file;    ///< in tests/data/invalid, without ".json"
  const char* path;    ///< expected ScenarioError::path()
  const char* phrase;  ///< expected inside what()
};

// clang-format off
const InvalidCase kInvalidCases[] = {
  {"unknown-drone-key", "drones[1] (id 2).formatoin",
   "unknown key; allowed keys here: id, k_nominal, w, sees_target, p0, v0, formation, design, u_max, tau (did you mean \"formation\"?)"},
  {"unknown-top-level-key", "gain", "unknown key; allowed keys here: name, target, drones"},
  {"phi-wrong-shape", "drones[1] (id 2).formation.Phi", "expected a 3 x 3 matrix (h0 has 3 entries), got 2 x 3"},
  {"phi-output-wrong-shape", "drones[1] (id 2).formation.phi", "expected a 3 x 2 matrix (one row per axis; h0 has 2 entries), got 2 x 2"},
  {"matrix-ragged-row", "drones[1] (id 2).formation.phi[1]", "expected 2 entries like row 0, got 1 entry"},
  {"number-overflow", "drones[1].w", "expected a finite number, got a literal beyond the double range"},
  {"duplicate-id", "drones[1] (id 1).id", "duplicate id 1, also used by drones[0]; ids must be unique"},
  {"missing-id", "drones[1].id", "required field missing (expected a positive integer)"},
  {"fractional-id", "drones[1].id", "expected a positive integer id, got 1.5"},
  {"zero-id", "drones[1].id", "expected a positive integer id, got 0"},
  {"string-number", "drones[1] (id 2).k_nominal", "expected a number, got the string \"2\""},
  {"non-positive-k-nominal", "drones[1] (id 2).k_nominal", "expected a positive number (> 0), got 0; the nominal damping"},
  {"sees-target-not-boolean", "drones[1] (id 2).sees_target", "expected true or false, got 1"},
  {"missing-sees-target", "drones[0] (id 1).sees_target", "required field missing"},
  {"empty-drones", "drones", "expected at least one drone, got an empty array"},
  {"edge-unknown-drone", "edges[0].to", "no drone has id 7 (ids: 1, 2)"},
  {"self-loop", "edges[1]", "self-loop: drone 2 cannot receive from itself; remove this edge"},
  {"duplicate-edge", "edges[1]", "duplicate of edges[0] (from 1 to 2); merge them"},
  {"zero-weight", "edges[0].weight", "expected a positive number (> 0), got 0; remove the edge"},
  {"negative-target-order", "target.order", "expected an integer order >= 0, got -1"},
  {"state0-wrong-length", "target.state0", "expected an array of 6 entries (3(order + 1) with order 1"},
  {"no-seer", "drones", "no drone sees the target; set \"sees_target\": true on at least one drone"},
  {"complex-pole-without-conjugate", "design.controller_poles[1]",
   "complex pole -1+2j has no conjugate in this list; add {\"re\": -1, \"im\": -2}"},
  {"conjugate-multiplicity", "design.controller_poles[1]", "complex pole -1+2j has no conjugate"},
  {"conjugate-in-other-axis", "drones[0] (id 1).design.controller_poles.x[0]", "complex pole -1+1j has no conjugate"},
  {"pole-not-hurwitz", "design.observer_poles[2]", "pole 0.5 has real part >= 0; the closed loop must be Hurwitz"},
  {"pole-on-imaginary-axis", "drones[0] (id 1).design.controller_poles[0]", "pole 0+1j has real part >= 0"},
  {"drone-design-empty", "drones[0] (id 1).design", "expected \"controller_poles\" and/or \"observer_poles\""},
  {"negative-mu-theta", "gains.mu_theta", "expected a positive number (> 0), got -20"},
  {"missing-gains", "gains", "required field missing"},
  {"initial-eta-wrong-count", "initial.eta", "expected one entry per drone (2, in the order of the \"drones\" array), got 1 entry"},
  {"initial-theta-wrong-length", "initial.theta[1] (id 2)", "expected an array of 6 entries (3(order + 1) with order 1), got 3 entries"},
  {"dt-exceeds-t-end", "simulation.dt", "expected dt <= t_end (1), got 2"},
  {"too-many-outputs", "simulation.dt", "t_end / dt = 1e+12 output steps; at most 10000000 are supported (raise dt)"},
  {"non-positive-rtol", "simulation.rtol", "expected a number >= 1e-15, got 0"},
  {"duplicate-key", "drones[0].k_nominal", "duplicate key; JSON keeps only the last value"},
};
// clang-format on

void PrintTo(const InvalidCase& c, std::ostream* os) { *os << c.file << ".json"; }

class ScenarioInvalidFile : public testing::TestWithParam<InvalidCase> {};

TEST_P(ScenarioInvalidFile, IsRefusedNamingPathAndExpectation) {
  const InvalidCase& c = GetParam();
  const std::string file = (kInvalidDir / (std::string(c.file) + ".json")).string();
  const ScenarioError e = error_of([&] { (void)load_scenario(file); });
  EXPECT_EQ(e.path(), c.path);
  const std::string what = e.what();
  EXPECT_EQ(what.rfind(std::string(c.path) + ": ", 0), 0u) << what;
  EXPECT_NE(what.find(c.phrase), std::string::npos) << what;
}

std::string case_name(const testing::TestParamInfo<InvalidCase>& info) {
  std::string name = info.param.file;
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
}

INSTANTIATE_TEST_SUITE_P(Rejects, ScenarioInvalidFile, testing::ValuesIn(kInvalidCases), case_name);

TEST(ScenarioInvalidFiles, EveryFileHasAnExpectation) {
  std::set<std::string> covered{"not-json"};  // checked by ScenarioFileErrors.NotJsonGivesTheParserPosition
  for (const InvalidCase& c : kInvalidCases) covered.insert(c.file);
  for (const auto& entry : fs::directory_iterator(kInvalidDir))
    EXPECT_TRUE(covered.count(entry.path().stem().string())) << entry.path() << " is not in kInvalidCases";
}

// Issue 10 item 11: a pole of -1e300 was accepted (and printed as 300 digits downstream);
// poles are bounded by 1e6 rad/s in magnitude (docs/interface.md).
TEST(ScenarioPoles, MagnitudeAboveTheBoundIsRefused) {
  std::string text(embedded_paper_scenario());
  const std::string from = "\"observer_poles\": [-1,";
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos);
  const ScenarioError e = error_of([&] {
    (void)parse_scenario(std::string(text).replace(at, from.size(), "\"observer_poles\": [-1e300,"));
  });
  EXPECT_EQ(e.path(), "design.observer_poles[0]");
  EXPECT_NE(std::string(e.what()).find("above 1e6 rad/s"), std::string::npos) << e.what();
  EXPECT_NO_THROW((void)parse_scenario(std::string(text).replace(at, from.size(), "\"observer_poles\": [-1e6,")));
}

}  // namespace
}  // namespace formpursuit
