// core/format and core/output_file: the one number formatter and the one file writer that
// every CSV, JSON fallback and report goes through.

#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "formpursuit/core/format.hpp"
#include "formpursuit/core/output_file.hpp"
#include "formpursuit/io/robust_report.hpp"
#include "formpursuit/core/errors.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(Format, ExactTextReadsBackToTheSameDouble) {
  // Values that need all 17 digits, subnormals and extremes: strtod must give the bits back.
  const std::vector<double> values{0.1, 1.0 / 3.0, -2.0 / 7.0, 1e-310, 5e-324, 1.7976931348623157e308,
                                   std::nextafter(1.0, 2.0), -0.0, 146.0, 3.15396e-07};
  for (double v : values) {
    const std::string s = format_exact(v);
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
    std::string appended = "x";
    append_exact(appended, v);
    EXPECT_EQ(appended, "x" + s);
  }
}

TEST(Format, ExactIsTheShortestRoundTripInPrintfNotation) {
  // The spelling rules of format_exact (core/format.hpp), one case each: %.17g's notation
  // (fixed for decimal exponents -4 .. 16), the fewest digits that read back.
  const std::pair<double, const char*> cases[] = {
      {0.1, "0.1"},                                  // %.17g: 0.10000000000000001
      {0.1 + 0.2, "0.30000000000000004"},            // 17 digits are the shortest here: as %.17g
      {1.0 / 3.0, "0.3333333333333333"},             // %.17g: 0.33333333333333331
      {0.0001, "0.0001"},                            // X = -4: fixed, as %.17g
      {0.00012, "0.00012"},
      {1e-05, "1e-05"},                              // X = -5: exponent, two digits
      {3.15396e-07, "3.15396e-07"},                  // %.17g: 3.1539599999999997e-07
      {146.0, "146"},                                // integers without a point
      {-350.0, "-350"},
      {100000.0, "100000"},                          // not 1e+05 (std::to_chars' own choice)
      {123456789012.0, "123456789012"},
      {1e16, "10000000000000000"},                   // X = 16: still fixed, as %.17g
      {1e17, "1e+17"},                               // X = 17: exponent, as %.17g
      {123456789012345678.0, "1.2345678901234568e+17"},  // to_chars alone: 123456789012345680
      {-1.5e21, "-1.5e+21"},
      {1e23, "1e+23"},                               // %.17g: 9.9999999999999992e+22
      {1472.0403, "1472.0403"},
      {-0.0, "-0"},                                  // the sign bit survives
      {0.0, "0"},
      {5e-324, "5e-324"},                            // the smallest subnormal
      {2.2250738585072014e-308, "2.2250738585072014e-308"},  // the smallest normal
      {1.7976931348623157e308, "1.7976931348623157e+308"},   // the largest double
  };
  for (const auto& [value, text] : cases) {
    EXPECT_EQ(format_exact(value), text);
    std::string appended = "x";
    append_exact(appended, value);
    EXPECT_EQ(appended, std::string("x") + text);
  }
}

/// The significant digits of a number's text (no sign, point, leading zeros or exponent).
std::string significant_digits(const std::string& text) {
  std::string digits;
  for (const char c : text.substr(0, text.find('e')))
    if (c >= '0' && c <= '9' && !(digits.empty() && c == '0')) digits += c;
  while (!digits.empty() && digits.back() == '0') digits.pop_back();
  return digits;
}

TEST(Format, ExactReadsBackBitForBitAndIsNeverLongerThanPrintf) {
  // A property over many doubles: strtod (and std::from_chars) of format_exact(x) is x bit for
  // bit, the text is no longer than %.17g's, uses the same notation (an exponent or not) and,
  // where it has as many significant digits as %.17g's text, is that very text.
  std::vector<double> values{0.1 + 0.2, 0.1, 1.0 / 3.0, -2.0 / 7.0, 1e-310, 5e-324, -5e-324,
                             std::numeric_limits<double>::max(), std::numeric_limits<double>::lowest(),
                             std::numeric_limits<double>::min(), std::numeric_limits<double>::epsilon(),
                             std::nextafter(1.0, 2.0), std::nextafter(1.0, 0.0), -0.0, 0.0, 9007199254740992.0,
                             9007199254740993.0, std::nextafter(9007199254740992.0, kInf), 3.15396e-07};
  for (int e = -324; e <= 308; ++e) {  // powers of ten (the decimal literal and pow's) and neighbours
    const double p = std::strtod(("1e" + std::to_string(e)).c_str(), nullptr);
    for (double v : {p, std::pow(10.0, e), std::nextafter(p, 0.0), std::nextafter(p, kInf), 2.5 * p, 9.999999 * p})
      values.insert(values.end(), {v, -v});
  }
  for (int k = -2000; k <= 2000; ++k) values.push_back(k * 0.05);  // output times and integers
  std::uint64_t state = 0x9e3779b97f4a7c15ULL;
  auto next = [&state] {  // SplitMix64 (a test-local copy: no dependence on core/rng here)
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  };
  for (int k = 0; k < 200000; ++k) {  // random bit patterns: every exponent, subnormals, signs
    const std::uint64_t bits = next();
    values.push_back(std::bit_cast<double>(bits));
    values.push_back(std::bit_cast<double>(bits & 0x800fffffffffffffULL));  // subnormal (or zero)
    values.push_back(static_cast<double>(static_cast<std::int64_t>(bits) >> (bits % 64)));  // integers
  }
  std::size_t checked = 0;
  for (const double x : values) {
    if (!std::isfinite(x)) continue;  // NaN payloads and infinities: NonFiniteValues... below
    const std::string s = format_exact(x);
    char printf_text[40];
    std::snprintf(printf_text, sizeof printf_text, "%.17g", x);
    const std::string p = printf_text;
    const double back = std::strtod(s.c_str(), nullptr);
    ASSERT_EQ(std::bit_cast<std::uint64_t>(back), std::bit_cast<std::uint64_t>(x)) << s << " from " << p;
    double from_chars_back = 0.0;
    std::from_chars(s.data(), s.data() + s.size(), from_chars_back);
    ASSERT_EQ(std::bit_cast<std::uint64_t>(from_chars_back), std::bit_cast<std::uint64_t>(x)) << s;
    ASSERT_LE(s.size(), p.size()) << s << " vs " << p;
    ASSERT_EQ(s.find('e') == std::string::npos, p.find('e') == std::string::npos) << s << " vs " << p;
    if (significant_digits(s).size() == significant_digits(p).size()) {
      ASSERT_EQ(s, p);
    }
    ++checked;
  }
  EXPECT_GT(checked, 600000u);
}

TEST(Format, NonFiniteValuesHaveOneSpellingInEveryFormatter) {
  for (double v : {kInf, -kInf, kNaN, -kNaN}) {
    const std::string expected = std::isnan(v) ? "nan" : v > 0 ? "inf" : "-inf";
    EXPECT_EQ(format_exact(v), expected);
    EXPECT_EQ(format_shortest(v), expected);
    EXPECT_EQ(format_significant(v), expected);
    EXPECT_EQ(format_significant(v, 10), expected);
    std::string s;
    append_exact(s, v);
    EXPECT_EQ(s, expected);
  }
}

TEST(Format, SignificantMatchesCppStreams) {
  // The reports used std::setprecision(d) before: the same text for the same digits.
  for (double v : {1472.0403, -0.330233922, 1e-12, 123456789.0, 0.5, 1.0 / 3.0})
    for (int digits : {3, 6, 10, 12}) {
      std::ostringstream os;
      os.precision(digits);
      os << v;
      EXPECT_EQ(format_significant(v, digits), os.str());
    }
}

TEST(Format, ShortestIsTheShortestRoundTripAndIntegersHaveNoFraction) {
  EXPECT_EQ(format_shortest(3.0), "3");
  EXPECT_EQ(format_shortest(-350.0), "-350");
  EXPECT_EQ(format_shortest(0.1), "0.1");
  EXPECT_EQ(format_shortest(1e300), "1e+300");
  EXPECT_EQ(std::strtod(format_shortest(1.0 / 3.0).c_str(), nullptr), 1.0 / 3.0);
}

TEST(Format, PaddedAlignsLikePrintf) {
  EXPECT_EQ(format_padded(1.5, 6), "   1.5");
  EXPECT_EQ(format_padded(1.5, -6), "1.5   ");
  EXPECT_EQ(format_padded(123456789.0, 4), "1.23457e+08");  // never truncated
}

TEST(Format, ComplexNumbersUseJ) {
  EXPECT_EQ(format_complex({-1.0, 0.0}), "-1");
  EXPECT_EQ(format_complex({-1.0, 2.5}), "-1 + 2.5j");
  EXPECT_EQ(format_complex({-1.0, -2.5}), "-1 - 2.5j");
}

TEST(Format, LongListsAreElidedWithTheirCount) {
  std::vector<std::string> few{"1", "2", "3"};
  EXPECT_EQ(elided_list(few), "1, 2, 3");
  std::vector<std::string> many;
  for (int k = 1; k <= 30; ++k) many.push_back(std::to_string(k));
  EXPECT_EQ(elided_list(many), "1, 2, 3, 4, 5, 6, 7, 8, 9, 10, ..., 27, 28, 29, 30 (30 in all; the JSON lists every one)");
  many.resize(24);
  EXPECT_EQ(elided_list(many).find("..."), std::string::npos);  // 24 items are shown in full
}

class OutputFile : public ::testing::Test {
 protected:
  std::filesystem::path dir_ = std::filesystem::temp_directory_path() /
                               ("formpursuit-format-test-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  void SetUp() override { std::filesystem::create_directories(dir_); }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  static std::string read(const std::filesystem::path& p) { return test::slurp(p.string()); }
};

TEST_F(OutputFile, AtomicWriteReplacesTheFileAndLeavesNoTemporary) {
  const auto path = dir_ / "out.csv";
  write_file_atomically(path.string(), "old\n");
  write_file_atomically(path.string(), "new\n");
  EXPECT_EQ(read(path), "new\n");
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1u);
}

TEST_F(OutputFile, AnUnwritableDirectoryIsAnErrorNamingThePath) {
  const auto path = dir_ / "no-such-dir" / "out.csv";
  try {
    write_file_atomically(path.string(), "x");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

TEST_F(OutputFile, StreamedFileIsInvisibleUntilCommittedAndGoneIfAbandoned) {
  const auto path = dir_ / "stream.csv";
  write_file_atomically(path.string(), "old\n");
  {
    AtomicFile f(path.string());
    f.write("new ");
    f.write("rows\n");
    EXPECT_EQ(read(path), "old\n");  // readers see the old file while the new one is written
  }  // abandoned: an error or an interrupt
  EXPECT_EQ(read(path), "old\n");
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1u);  // no temporary left behind
  AtomicFile f(path.string());
  f.write("new rows\n");
  f.commit();
  EXPECT_EQ(read(path), "new rows\n");
}

TEST_F(OutputFile, StreamedFileThroughASymlinkKeepsTheLink) {
  const auto target = dir_ / "target.csv", link = dir_ / "link.csv";
  write_file_atomically(target.string(), "old\n");
  std::filesystem::create_symlink(target, link);
  AtomicFile f(link.string());
  f.write("a,b\n");
  f.commit();
  EXPECT_TRUE(std::filesystem::is_symlink(link));
  EXPECT_EQ(read(target), "a,b\n");
}

TEST(RobustReport, CurvePointCountIsBounded) {
  EXPECT_THROW(check_curve_points(1), UsageError);
  EXPECT_THROW(check_curve_points(kMaxCurvePoints + 1), UsageError);
  EXPECT_NO_THROW(check_curve_points(2));
}

TEST(RobustReport, IntervalsCsvRowsReadBackExactly) {
  const Scenario scenario = paper_scenario();
  RobustnessOptions options;
  options.w_min = -5;
  options.w_max = 5;
  const RobustAnalysis a = robust_analysis(scenario, options);
  std::istringstream csv(robust_intervals_csv(scenario, a));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "drone,w_lo,w_hi,margin,w_at_margin");
  std::size_t rows = 0;
  for (std::size_t i = 0; i < a.sets.size(); ++i)
    for (const auto& iv : a.sets[i].intervals) {
      ASSERT_TRUE(std::getline(csv, line));
      std::istringstream fields(line);
      std::string id, lo, hi;
      std::getline(fields, id, ',');
      std::getline(fields, lo, ',');
      std::getline(fields, hi, ',');
      EXPECT_EQ(std::stoi(id), scenario.drones[i].id);
      EXPECT_EQ(std::strtod(lo.c_str(), nullptr), iv.lo);
      EXPECT_EQ(std::strtod(hi.c_str(), nullptr), iv.hi);
      ++rows;
    }
  EXPECT_GT(rows, 0u);
  EXPECT_FALSE(std::getline(csv, line));
}

TEST(RobustReport, CurveCsvHasBothEndsOfTheRange) {
  const Scenario scenario = paper_scenario();
  RobustnessOptions options;
  options.w_min = -1;
  options.w_max = 2;
  const RobustAnalysis a = robust_analysis(scenario, options);
  std::istringstream csv(abscissa_curve_csv(scenario, a, 4));
  std::string header, first, line, last;
  std::getline(csv, header);
  EXPECT_EQ(header, "w,abscissa_1,abscissa_2,abscissa_3,abscissa_4");
  std::getline(csv, first);
  int rows = 1;
  while (std::getline(csv, line)) last = line, ++rows;
  EXPECT_EQ(rows, 4);
  EXPECT_EQ(first.substr(0, first.find(',')), "-1");
  EXPECT_EQ(last.substr(0, last.find(',')), "2");
  // Column k + 1 is drone k's abscissa at that w, exactly as the evaluator gives it.
  const std::string a1 = first.substr(first.find(',') + 1, first.find(',', first.find(',') + 1) - first.find(',') - 1);
  EXPECT_EQ(std::strtod(a1.c_str(), nullptr), a.model.drones[0].abscissa(-1.0));
}

}  // namespace
}  // namespace formpursuit
