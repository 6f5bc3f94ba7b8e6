#include "formpursuit/core/format.hpp"

#include <cmath>
#include <cstdio>

namespace formpursuit {

std::string format_exact(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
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
