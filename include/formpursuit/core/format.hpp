#pragma once
/// @file
/// Format: the one home of number and list formatting for every output of the library
/// (CSV, JSON fallbacks, text reports). Exact values are round-trip `%.17g`; non-finite values
/// are written inf, -inf, nan everywhere.

#include <string>
#include <vector>

namespace formpursuit {

/// Round-trip exact text of a double (`%.17g`); non-finite values as inf, -inf, nan.
std::string format_exact(double value);

/// Items joined by ", "; a list of more than 24 shows its first 10 and last 4 items and the
/// count, so that text reports stay readable for swarms of thousands (the JSON keeps all).
std::string elided_list(const std::vector<std::string>& items);

}  // namespace formpursuit
