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
/// std::to_chars(scientific) without a precision gives the shortest digits d1..dn (n <= 17)
/// that read back to `value` (the nearest such string when several have n digits) and the
/// decimal exponent X of d1, as `[-]d1[.d2..dn]e(+|-)XX[X]`. That text is kept when X < -4 or
/// X >= 17 (where %.17g writes an exponent); otherwise the same digits are laid out without
/// one, as %g does: `d1..d(X+1)[.d(X+2)..dn]` (zeros up to the units when n <= X + 1), or
/// `0.0..0d1..dn` with -X-1 zeros after the point for X < 0.
char* write_exact(char* out, double value) {
  char sci[32];
  const char* const end = std::to_chars(sci, sci + sizeof sci, value, std::chars_format::scientific).ptr;
  const char* p = sci;
  if (*p == '-') *out++ = *p++;
  const char* e = end[-5] == 'e' ? end - 5 : end - 4;  // two exponent digits, three from 1e100
  int exponent = 10 * (e[2] - '0') + (e[3] - '0');
  if (e + 5 == end) exponent = 10 * exponent + (e[4] - '0');
  if (e[1] == '-') exponent = -exponent;
  if (exponent < -4 || exponent >= 17) {
    const auto n = static_cast<std::size_t>(end - p);
    std::memcpy(out, p, n);
    return out + n;
  }
  const char* const tail = p + 2;                                           // d2..dn
  const std::size_t rest = e - p > 1 ? static_cast<std::size_t>(e - p - 2) : 0;  // n - 1
  if (exponent < 0) {
    *out++ = '0';
    *out++ = '.';
    for (int k = -1; k > exponent; --k) *out++ = '0';
    *out++ = *p;
    std::memcpy(out, tail, rest);
    return out + rest;
  }
  *out++ = *p;
  const auto x = static_cast<std::size_t>(exponent);
  if (rest <= x) {
    std::memcpy(out, tail, rest);
    std::memset(out + rest, '0', x - rest);
    return out + x;
  }
  std::memcpy(out, tail, x);
  out += x;
  *out++ = '.';
  std::memcpy(out, tail + x, rest - x);
  return out + (rest - x);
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
