#pragma once
/// @file
/// Format: the one home of number and list formatting for every output of the library
/// (CSV, JSON fallbacks, text reports, error messages). Every function writes non-finite
/// values as inf, -inf and nan (never -nan), and complex numbers as `a + bj`.
///
/// Which to use:
///   - format_exact: data meant to be read back (CSV, Matrix Market, the x0/times/reference
///     exports, round-trip numbers in text): the shortest text that reads back to the same
///     double, in %.17g's notation;
///   - format_shortest: a value quoted back to the user as they would write it in a scenario
///     file (the shortest text that reads back to the same double; integers without ".0");
///   - format_significant: a value for reading in a report or summary (%.<digits>g).

#include <complex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace formpursuit {

/// Round-trip exact text of a double: the shortest decimal digits that read back (strtod,
/// std::from_chars, Python's float, NumPy) to the same double bit for bit, by std::to_chars
/// (Ryu), spelled in the notation printf's `%.17g` chooses, so that the text is %.17g's with
/// the superfluous digits dropped:
///   - the digits d1..dn (n <= 17) are the fewest that round-trip; among those, the nearest to
///     the value (0.1 + 0.2 -> 0.30000000000000004, 0.1 -> 0.1, not 0.10000000000000001);
///   - with X the decimal exponent of d1 (value = d1.d2..dn x 10^X), the text is fixed when
///     -4 <= X < 17 (0.0001, 0.00012, 146, 100000, 123456789012, 10000000000000000) and
///     d1[.d2..dn]e(+|-)XX otherwise, with at least two exponent digits as printf writes them
///     (1e-05, 3.15396e-07, 1e+17, 5e-324, 1.7976931348623157e+308); no trailing zeros after
///     a point, no point without a fraction digit, no leading '+', no thousands separators
///     (locale independent);
///   - -0 is "-0" (its sign bit reads back), inf "inf", -inf "-inf", every NaN "nan" (strtod
///     reads these tokens; they are %.17g's spelling, never "-nan").
/// X is that of the shortest digits, which can differ from %.17g's own by one where the
/// shortest text is a power of ten and the double lies below it (1e+23, %.17g
/// 9.9999999999999992e+22); at both ends of the fixed range (1e-4 lies above its decimal value,
/// 1e17 is exact) the notation is the same as %.17g's for every double. Never longer than
/// %.17g's text (at most 24 characters). test: Format.ExactIsTheShortestRoundTripInPrintfNotation.
std::string format_exact(double value);

/// Appends format_exact(value) to `out` without a temporary string (the CSV writers' hot loop).
void append_exact(std::string& out, double value);

/// The shortest text that reads back to the same double (std::to_chars' own notation: the
/// shorter of fixed and scientific, 1e-04), integers below 1e15 written out in full (100000,
/// not 1e+05) and -0 as 0: a value quoted back in a message; non-finite values as inf, -inf, nan.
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
