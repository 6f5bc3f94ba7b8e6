#pragma once
/// @file
/// Format: the one home of number and list formatting for every output of the library
/// (CSV, JSON fallbacks, text reports, error messages). Every function writes non-finite
/// values as inf, -inf and nan (never -nan), and complex numbers as `a + bj`.
///
/// Which to use:
///   - format_exact: data meant to be read back (CSV, Matrix Market, JSON fallbacks): %.17g;
///   - format_shortest: a value quoted back to the user as they would write it in a scenario
///     file (the shortest text that reads back to the same double; integers without ".0");
///   - format_significant: a value for reading in a report or summary (%.<digits>g).

#include <complex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace formpursuit {

/// Round-trip exact text of a double (`%.17g`); non-finite values as inf, -inf, nan.
std::string format_exact(double value);

/// Appends format_exact(value) to `out` without a temporary string (the CSV writers' hot loop).
void append_exact(std::string& out, double value);

/// The shortest text that reads back to the same double (std::to_chars), integers below 1e15
/// written out in full (100000, not 1e+05); non-finite values as inf, -inf, nan.
std::string format_shortest(double value);

/// `%.<digits>g` (default 6, as C++ streams print); non-finite values as inf, -inf, nan.
std::string format_significant(double value, int digits = 6);

/// format_significant padded with spaces to `width` characters: right-aligned for width > 0,
/// left-aligned for width < 0 (printf's `%12.6g` and `%-10.6g`).
std::string format_padded(double value, int width, int digits = 6);

/// `a`, `a + bj` or `a - bj` with both parts by format_significant(digits).
std::string format_complex(std::complex<double> value, int digits = 6);

/// The fields of `text` between `separator`s, empty ones included ("a::b" has three).
std::vector<std::string_view> split_text(std::string_view text, char separator);

/// User text (a scenario name, a JSON key, a file name, a command-line word) made safe to print:
/// every control character (below 0x20, and 0x7f) becomes an escape (`\n`, `\t`, `\r`, `\x1b`),
/// so that a crafted file cannot start a line of its own (a fake `error:` line) or send terminal
/// escape sequences. Everything else, UTF-8 included, is kept byte for byte. Used wherever the
/// library or the CLI prints text it did not write itself (every `error:` line goes through it).
std::string escape_control(std::string_view text);

/// The strict reading of a number typed by a user: an optional sign, decimal digits with an
/// optional fraction and an optional exponent (`12`, `-0.5`, `.5`, `1e-3`, `2.5E+4`), and
/// nothing else: no hexadecimal (`0x10`), no leading or trailing blanks or junk (`1e-2x`), no
/// `nan`; `inf` / `+inf` / `-inf` / `infinity` only when `allow_infinity`. A decimal literal
/// beyond the double range (`1e999`) is refused too (it is not the number written).
/// @return the value, or nullopt when the text is not such a number.
std::optional<double> parse_decimal(std::string_view text, bool allow_infinity = false);

/// Items joined by ", "; a list of more than 24 shows its first 10 and last 4 items and the
/// count, so that text reports stay readable for swarms of thousands (the JSON keeps all).
std::string elided_list(const std::vector<std::string>& items);

}  // namespace formpursuit
