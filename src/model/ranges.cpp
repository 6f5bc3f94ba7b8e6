#include "formpursuit/model/ranges.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "formpursuit/core/format.hpp"

namespace formpursuit {
namespace {

/// A bound as the user would write it.
std::string bound_text(double x) { return format_shortest(x); }

/// The text quoted back in a refusal: escaped (it is user input) and cut to a readable length.
std::string quoted(std::string_view text) {
  std::string shown = escape_control(text.substr(0, std::min<std::size_t>(text.size(), 40)));
  if (text.size() > 40) shown += "...";
  return "'" + shown + "'";
}

std::string with_fix(std::string message, const RealRange& range) {
  if (!range.fix.empty()) message += "; " + std::string(range.fix);
  return message;
}

}  // namespace

std::string range_expectation(const RealRange& r) {
  const bool lo = std::isfinite(r.lo), hi = std::isfinite(r.hi);
  std::string text;
  if (!lo && !hi) {
    text = r.allow_infinity ? "a number" : "a finite number";
  } else if (lo && !hi) {
    text = r.lo == 0.0 && r.lo_open ? "a positive number (> 0)" : "a number " + std::string(r.lo_open ? "> " : ">= ") + bound_text(r.lo);
  } else if (!lo && hi) {
    text = "a number " + std::string(r.hi_open ? "< " : "<= ") + bound_text(r.hi);
  } else {
    text = "a number in " + std::string(r.lo_open ? "(" : "[") + bound_text(r.lo) + ", " + bound_text(r.hi) +
           (r.hi_open ? ")" : "]");
  }
  if (r.allow_infinity && (std::isinf(r.lo) || std::isinf(r.hi))) text += " (or " + std::string(std::isinf(r.hi) ? "inf" : "-inf") + ")";
  return text;
}

bool in_range(const RealRange& r, double x) {
  if (std::isnan(x)) return false;
  if (std::isinf(x)) return r.allow_infinity && (x > 0 ? std::isinf(r.hi) : std::isinf(r.lo));
  if (r.lo_open ? !(x > r.lo) : !(x >= r.lo)) return false;
  if (r.hi_open ? !(x < r.hi) : !(x <= r.hi)) return false;
  return true;
}

std::optional<std::string> range_violation(const RealRange& r, double value) {
  if (in_range(r, value)) return std::nullopt;
  return with_fix("expected " + range_expectation(r) + ", got " + format_shortest(value), r);
}

std::optional<std::string> option_text_violation(const RealRange& r, std::string_view text, double* value) {
  const std::optional<double> x = parse_decimal(text, r.allow_infinity);
  if (!x) return with_fix("expected " + range_expectation(r) + " (decimal digits, like 0.05 or 1e-3), got " + quoted(text), r);
  if (value) *value = *x;
  return range_violation(r, *x);
}

std::optional<std::string> count_text_violation(const CountRange& r, std::string_view text) {
  const std::string expected = "expected a whole number " + std::to_string(r.lo) + " .. " + std::to_string(r.hi) + ", got ";
  const bool digits = !text.empty() && text.size() <= 20 &&
                      std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!digits) return expected + quoted(text);
  // 20 digits can exceed 2^64 - 1: compare as text first.
  if (text.size() == 20 && text > std::string_view("18446744073709551615")) return expected + quoted(text);
  const std::uint64_t n = std::stoull(std::string(text));
  if (n < r.lo || n > r.hi) return expected + quoted(text);
  return std::nullopt;
}

std::optional<std::string> output_grid_violation(double t_end, double dt) {
  if (dt > t_end) return "expected dt <= t_end (" + format_shortest(t_end) + "), got " + format_shortest(dt);
  if (t_end / dt > kMaxOutputSteps) {
    char steps[32];
    std::snprintf(steps, sizeof steps, "%.3g", t_end / dt);
    return std::string("t_end / dt = ") + steps + " output steps; at most " + format_shortest(kMaxOutputSteps) +
           " are supported (raise dt)";
  }
  return std::nullopt;
}

}  // namespace formpursuit
