#include "formpursuit/ode/switched.hpp"

#include "formpursuit/ode/structured_propagator.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

namespace formpursuit {
namespace {

using Eigen::VectorXd;

/// One interval's share of the run: its local times (its start, the outputs inside, its end
/// unless the run ends first) and for each the global output index, -1 for a point that is
/// no output (a switching instant between outputs, or the start already reported).
struct Piece {
  std::size_t system{0};
  std::vector<double> local;
  std::vector<long> global;
};

void check_intervals(const std::vector<SwitchedInterval>& intervals, std::size_t systems, const char* who) {
  if (systems == 0) throw std::invalid_argument(std::string(who) + ": no system");
  if (intervals.empty()) throw std::invalid_argument(std::string(who) + ": no interval");
  for (std::size_t j = 0; j < intervals.size(); ++j) {
    if (intervals[j].system >= systems) throw std::invalid_argument(std::string(who) + ": system index out of range");
    if (j > 0 && !(intervals[j].start > intervals[j - 1].start))
      throw std::invalid_argument(std::string(who) + ": interval starts must increase strictly");
  }
}

std::vector<Piece> plan(const std::vector<double>& times, const std::vector<SwitchedInterval>& iv) {
  if (times.empty()) throw std::invalid_argument("switched integrator: no output time");
  const double t0 = times.front(), t_end = times.back();
  const double tol = 1e-12 * std::max(1.0, std::abs(t_end));
  if (iv.front().start > t0 + tol)
    throw std::invalid_argument("switched integrator: the first interval starts after the first output time");
  std::size_t j = 0;
  while (j + 1 < iv.size() && iv[j + 1].start <= t0 + tol) ++j;
  const std::size_t n = times.size();
  std::size_t k = 1;
  std::vector<Piece> pieces;
  for (bool first = true; j < iv.size(); ++j, first = false) {
    const double a = first ? t0 : iv[j].start;
    const double b = j + 1 < iv.size() ? iv[j + 1].start : std::numeric_limits<double>::infinity();
    Piece p;
    p.system = iv[j].system;
    p.local.push_back(a);
    p.global.push_back(first ? 0 : -1);
    while (k < n && times[k] < b - tol) {
      p.local.push_back(times[k]);
      p.global.push_back(static_cast<long>(k));
      ++k;
    }
    if (k < n && std::abs(times[k] - b) <= tol) {  // an output at the switching instant
      p.local.push_back(b);
      p.global.push_back(static_cast<long>(k));
      ++k;
    } else if (k < n) {
      p.local.push_back(b);
      p.global.push_back(-1);
    }
    if (p.local.size() > 1 || first) pieces.push_back(std::move(p));
    if (k >= n) break;
  }
  return pieces;
}

void accumulate(IntegratorStatistics& total, const IntegratorStatistics& s) {
  total.steps += s.steps;
  total.rhs_evals += s.rhs_evals;
  total.linear_setups += s.linear_setups;
  total.linsys_evals += s.linsys_evals;
  total.nonlinear_iterations += s.nonlinear_iterations;
  total.nonlinear_failures += s.nonlinear_failures;
  total.error_test_failures += s.error_test_failures;
  total.expm_evaluations += s.expm_evaluations;
  total.restarts += s.restarts + 1;
  total.linear_iterations += s.linear_iterations;
  total.linear_failures += s.linear_failures;
  total.last_order = s.last_order;
  total.last_step = s.last_step;
}

/// Propagates one piece from x through its local times, calling `point(li, x)` at each
/// (li = 0 included); returns the piece's own result.
using PiecePropagator = std::function<IntegrationResult(const Piece&, const VectorXd& x,
                                                        const std::function<bool(std::size_t, const Eigen::Ref<const VectorXd>&)>& point)>;

IntegrationResult run_pieces(const Eigen::Ref<const VectorXd>& x0, const std::vector<double>& times,
                             const std::vector<SwitchedInterval>& intervals, const Observer& observer,
                             const PiecePropagator& propagate) {
  const std::vector<Piece> pieces = plan(times, intervals);
  IntegrationResult result;
  VectorXd x = x0, x_end = x0;
  bool stopped = false;
  for (const Piece& piece : pieces) {
    const IntegrationResult r = propagate(piece, x, [&](std::size_t li, const Eigen::Ref<const VectorXd>& xs) {
      if (li + 1 == piece.local.size()) x_end = xs;
      const long g = piece.global[li];
      if (g < 0) return true;
      ++result.outputs;
      if (!observer(static_cast<std::size_t>(g), times[static_cast<std::size_t>(g)], xs)) {
        stopped = true;
        return false;
      }
      return true;
    });
    accumulate(result.stats, r.stats);
    if (!r.failure.empty()) {
      result.failure = r.failure;
      result.stopped_early = true;
      return result;
    }
    if (stopped) {
      result.stopped_early = true;
      return result;
    }
    x = x_end;
  }
  return result;
}

class SwitchedIntegrator final : public Integrator {
 public:
  SwitchedIntegrator(std::vector<std::unique_ptr<Integrator>> systems, std::vector<SwitchedInterval> intervals)
      : systems_(std::move(systems)), intervals_(std::move(intervals)) {
    for (const auto& s : systems_)
      if (!s) throw std::invalid_argument("make_switched_integrator: a null integrator");
    check_intervals(intervals_, systems_.size(), "make_switched_integrator");
  }
  std::string name() const override { return "switched-" + systems_.front()->name(); }

  IntegrationResult integrate(const Eigen::Ref<const VectorXd>& x0, const std::vector<double>& times,
                              const Observer& observer) override {
    return run_pieces(x0, times, intervals_, observer, [&](const Piece& p, const VectorXd& x, const auto& point) {
      return systems_[p.system]->integrate(x, p.local, [&](std::size_t li, double, const Eigen::Ref<const VectorXd>& xs) {
        return point(li, xs);
      });
    });
  }

 private:
  std::vector<std::unique_ptr<Integrator>> systems_;
  std::vector<SwitchedInterval> intervals_;
};

class SwitchedExactIntegrator final : public Integrator {
 public:
  SwitchedExactIntegrator(const std::vector<SparseMatrixCSR>& systems, std::vector<SwitchedInterval> intervals)
      : intervals_(std::move(intervals)) {
    check_intervals(intervals_, systems.size(), "make_switched_exact_integrator");
    for (const SparseMatrixCSR& A : systems) {
      if (A.rows() != A.cols() || A.rows() != systems.front().rows())
        throw std::invalid_argument("make_switched_exact_integrator: the matrices must be square and of one size");
      propagators_.push_back(std::make_unique<StructuredPropagator>(A));
    }
  }
  std::string name() const override { return "switched-expm"; }

  IntegrationResult integrate(const Eigen::Ref<const VectorXd>& x0, const std::vector<double>& times,
                              const Observer& observer) override {
    if (x0.size() != propagators_.front()->dim()) throw std::invalid_argument("switched-expm: x0 has the wrong size");
    for (std::size_t k = 1; k < times.size(); ++k)
      if (!(times[k] > times[k - 1])) throw std::invalid_argument("switched-expm: output times must increase strictly");
    for (auto& p : propagators_) p->clear();
    // As the exact propagator: steps k dt - (k - 1) dt that differ by rounding share one expm.
    const double same_step = 1e-12 * std::max(1.0, std::abs(times.back()));
    return run_pieces(x0, times, intervals_, observer, [&](const Piece& p, const VectorXd& x0p, const auto& point) {
      IntegrationResult r;
      VectorXd x = x0p, next(x0p.size());
      if (!point(0, x)) { r.stopped_early = true; return r; }
      for (std::size_t k = 1; k < p.local.size(); ++k) {
        const double h = p.local[k] - p.local[k - 1];
        StructuredPropagator& propagator = *propagators_[p.system];
        if (propagator.select(h, same_step)) ++r.stats.expm_evaluations;
        propagator.apply(x, next);
        x.swap(next);
        ++r.stats.steps;
        if (!point(k, x)) { r.stopped_early = true; break; }
      }
      return r;
    });
  }

 private:
  // One structured exact propagator per system (ode/structured_propagator.hpp), each caching
  // its blocks per step: the same arithmetic as the fixed loop's `expm`, so a schedule of one
  // graph gives the static run's bits.
  std::vector<std::unique_ptr<StructuredPropagator>> propagators_;
  std::vector<SwitchedInterval> intervals_;
};

}  // namespace

std::unique_ptr<Integrator> make_switched_integrator(std::vector<std::unique_ptr<Integrator>> systems,
                                                     std::vector<SwitchedInterval> intervals) {
  return std::make_unique<SwitchedIntegrator>(std::move(systems), std::move(intervals));
}

std::unique_ptr<Integrator> make_switched_exact_integrator(const std::vector<SparseMatrixCSR>& systems,
                                                           std::vector<SwitchedInterval> intervals) {
  return std::make_unique<SwitchedExactIntegrator>(systems, std::move(intervals));
}

}  // namespace formpursuit
