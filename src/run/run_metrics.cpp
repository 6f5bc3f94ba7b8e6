#include "formpursuit/run/run_metrics.hpp"

#include <cmath>
#include <limits>

namespace formpursuit {

void RunMetricsAccumulator::add(std::size_t k, const Outputs& out) {
  const double e = out.max_error();
  if (k == 0) e0_ = e;
  last_ = e;
  rows_ = k + 1;
  if (k >= planned_ / 2) {  // the last half of the planned output times
    sum_sq_ += e * e;
    ++in_half_;
  }
}

RunMetrics RunMetricsAccumulator::finish(bool complete) const {
  RunMetrics m;
  complete = complete && rows_ == planned_;
  m.converged = complete && std::isfinite(last_) && last_ <= 0.01 * e0_;
  m.rms_error = complete && in_half_ > 0 ? std::sqrt(sum_sq_ / static_cast<double>(in_half_))
                                         : std::numeric_limits<double>::infinity();
  return m;
}

}  // namespace formpursuit
