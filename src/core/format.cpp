#include "formpursuit/core/format.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <system_error>


namespace formpursuit {
namespace {

/// The spelling of a non-finite value, nullptr for a finite one.
const char* non_finite(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return nullptr;
}

/// The shortest round-trip text of a finite `value` in %.17g's notation (format_exact's
/// rules), written at `out` (32 bytes suffice: 24 at most); returns the end.
///
/// std::to_chars without a format gives the shortest digits d1..dn (n <= 17) that read back to
/// `value` (the nearest such string when several have n digits), fixed or as d1[.d2..dn]e(+|-)XX
/// with X the decimal exponent of d1, whichever text is shorter (fixed on a tie). %.17g's
/// notation is fixed exactly for -4 <= X < 17, so two cases are laid out again, both with the
/// same digits: a fixed integer of 18 digits or more (X >= 17, e.g. 123456789012345680000)
/// gets an exponent, and an exponent X in -4 .. 16 (0.0001 written 1e-04, 100000 written
/// 1e+05, 1.2e+08) is written out as %g does: d1..d(X+1)[.d(X+2)..dn], with zeros up to the
/// units when n <= X + 1, or 0.0..0d1..dn with -X-1 zeros after the point for X < 0. Every
/// other value (350.2272984090866, 0.05, 3.15396e-07) is to_chars' text as it is.
char* write_exact(char* out, double value) {
  char* const end = std::to_chars(out, out + 32, value).ptr;
  const char* const p = out + (*out == '-');  // the digits
  const char* e = p;
  bool point = false;
  for (; e != end && *e != 'e'; ++e) point |= *e == '.';
  if (e == end) {  // fixed: X >= 17 only for an integer of 18 digits or more
    if (point || end - p < 18) return end;
    return std::to_chars(out, out + 32, value, std::chars_format::scientific).ptr;
  }
  int exponent = 0;
  for (const char* q = e + 2; q != end; ++q) exponent = 10 * exponent + (*q - '0');
  if (e[1] == '-') exponent = -exponent;
  if (exponent < -4 || exponent >= 17) return end;
  char digits[17];
  std::size_t n = 0;
  for (const char* q = p; q != e; ++q)
    if (*q != '.') digits[n++] = *q;
  char* o = out + (p - out);
  if (exponent < 0) {
    *o++ = '0';
    *o++ = '.';
    for (int k = -1; k > exponent; --k) *o++ = '0';
    std::memcpy(o, digits, n);
    return o + n;
  }
  const auto integer_digits = static_cast<std::size_t>(exponent) + 1;
  if (n <= integer_digits) {
    std::memcpy(o, digits, n);
    o += n;
    for (std::size_t k = n; k < integer_digits; ++k) *o++ = '0';
    return o;
  }
  std::memcpy(o, digits, integer_digits);
  o += integer_digits;
  *o++ = '.';
  std::memcpy(o, digits + integer_digits, n - integer_digits);
  return o + (n - integer_digits);
}

}  // namespace

std::string escape_control(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x20 && byte != 0x7f) {
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[byte >> 4];
      out += kHex[byte & 0xf];
    }
  }
  return out;
}

std::optional<double> parse_decimal(std::string_view text, bool allow_infinity) {
  std::string_view body = text;
  const bool negative = !body.empty() && body.front() == '-';
  if (!body.empty() && (body.front() == '-' || body.front() == '+')) body.remove_prefix(1);
  if (body == "inf" || body == "infinity") {
    if (!allow_infinity) return std::nullopt;
    return negative ? -HUGE_VAL : HUGE_VAL;
  }
  // The grammar, checked by hand: std::from_chars alone would take "inf", "nan" and, with
  // other flags, hexadecimal.
  auto digit = [](char c) { return c >= '0' && c <= '9'; };
  std::size_t i = 0, mantissa_digits = 0;
  while (i < body.size() && digit(body[i])) ++i, ++mantissa_digits;
  if (i < body.size() && body[i] == '.') {
    ++i;
    while (i < body.size() && digit(body[i])) ++i, ++mantissa_digits;
  }
  if (mantissa_digits == 0) return std::nullopt;
  if (i < body.size() && (body[i] == 'e' || body[i] == 'E')) {
    ++i;
    if (i < body.size() && (body[i] == '+' || body[i] == '-')) ++i;
    std::size_t exponent_digits = 0;
    while (i < body.size() && digit(body[i])) ++i, ++exponent_digits;
    if (exponent_digits == 0) return std::nullopt;
  }
  if (i != body.size()) return std::nullopt;
  double value = 0.0;
  const auto [end, error] = std::from_chars(body.data(), body.data() + body.size(), value, std::chars_format::general);
  if (error != std::errc() || end != body.data() + body.size()) return std::nullopt;  // out of range: 1e999
  return negative ? -value : value;
}

std::string format_exact(double value) {
  if (const char* s = non_finite(value)) return s;
  char buffer[32];
  return std::string(buffer, write_exact(buffer, value));
}

void append_exact(std::string& out, double value) {
  if (const char* s = non_finite(value)) {
    out += s;
    return;
  }
  char buffer[32];
  out.append(buffer, write_exact(buffer, value));
}

std::string format_shortest(double value) {
  if (const char* s = non_finite(value)) return s;
  if (value == std::floor(value) && std::abs(value) < 1e15) return std::to_string(static_cast<long long>(value));
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, value).ptr;  // shortest round trip
  return std::string(buffer, end);
}

std::string format_significant(double value, int digits) {
  if (const char* s = non_finite(value)) return s;
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", digits, value);
  return buffer;
}

std::string format_padded(double value, int width, int digits) {
  std::string s = format_significant(value, digits);
  const std::size_t w = static_cast<std::size_t>(std::abs(width));
  if (s.size() >= w) return s;
  return width > 0 ? std::string(w - s.size(), ' ') + s : s + std::string(w - s.size(), ' ');
}

std::string format_complex(std::complex<double> value, int digits) {
  std::string s = format_significant(value.real(), digits);
  if (value.imag() != 0.0)
    s += (value.imag() > 0 ? " + " : " - ") + format_significant(std::abs(value.imag()), digits) + "j";
  return s;
}

std::vector<std::string_view> split_text(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  for (std::size_t at; (at = text.find(separator, start)) != std::string_view::npos; start = at + 1)
    parts.push_back(text.substr(start, at - start));
  parts.push_back(text.substr(start));
  return parts;
}

std::string elided_list(const std::vector<std::string>& items) {
  constexpr std::size_t kFull = 24, kHead = 10, kTail = 4;
  const bool elide = items.size() > kFull;
  std::string s;
  for (std::size_t k = 0; k < items.size(); ++k) {
    if (elide && k == kHead) {
      s += ", ...";
      k = items.size() - kTail;
    }
    if (k) s += ", ";
    s += items[k];
  }
  if (elide) s += " (" + std::to_string(items.size()) + " in all; the JSON lists every one)";
  return s;
}

}  // namespace formpursuit
