#include "formpursuit/ode/structured_propagator.hpp"

#include "formpursuit/numerics/strong_components.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define FORMPURSUIT_PANEL_AVX2 1
#endif

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

/// Rows per panel of a subsystem's row block. A panel's columns stop at the end of its last
/// row's SCC; smaller panels skip more zeros, larger ones make longer mat-vecs (Eigen's kernel
/// works on 4-8 rows at once). Instructions of apply() over the paper run's 1200 steps
/// (callgrind, `simulate --method expm`): 28.5 M at 4 rows, 22.4 M at 8, 19.9 M at 16, 22.3 M
/// at 64 (one panel per axis); docs/performance.md section 11.
constexpr Index kPanelRows = 16;

Index find_root(std::vector<Index>& parent, Index v) {
  while (parent[static_cast<std::size_t>(v)] != v) {
    parent[static_cast<std::size_t>(v)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(v)])];
    v = parent[static_cast<std::size_t>(v)];
  }
  return v;
}

/// A[rows, cols] as a dense matrix (rows and cols: state lists).
MatrixXd dense_part(const SparseMatrixCSR& A, const std::vector<Index>& states, std::vector<Index>& position) {
  const Index m = static_cast<Index>(states.size());
  for (Index k = 0; k < m; ++k) position[static_cast<std::size_t>(states[static_cast<std::size_t>(k)])] = k;
  MatrixXd M = MatrixXd::Zero(m, m);
  for (Index k = 0; k < m; ++k)
    for (SparseMatrixCSR::InnerIterator it(A, states[static_cast<std::size_t>(k)]); it; ++it) {
      const Index c = position[static_cast<std::size_t>(it.col())];
      if (c >= 0) M(k, c) = it.value();
    }
  for (Index s : states) position[static_cast<std::size_t>(s)] = -1;
  return M;
}

#if FORMPURSUIT_PANEL_AVX2
/// y = P x for a column-major rows x cols panel P, 4 rows per AVX2 register. Each y_i is
/// the same sum as Eigen's column-major gemv (the SSE2 kernel of the portable build): starting
/// from 0, y_i += P(i, j) x_j for j = 0, 1, ... in order, a rounded multiply then a rounded add
/// (the "avx2" target has no FMA, so none is contracted), and the result stored as c + 0 as
/// Eigen's y = alpha c + 0 does: bit-identical to `y.noalias() = P * x`, twice the width.
/// Blocks of 16 rows keep four independent add chains in flight (the add latency, not the
/// width, bounds a chain); the last 1-3 rows are masked lanes of one register.
/// Test SampleSpeed.Avx2PanelKernelIsBitIdenticalToEigen.
__attribute__((target("avx2"))) void structured_panel_product_avx2(const double* P, Index rows, Index cols,
                                                                    const double* x, double* y) {
  const __m256d zero = _mm256_setzero_pd();
  Index i = 0;
  for (; i + 16 <= rows; i += 16) {
    __m256d c0 = zero, c1 = zero, c2 = zero, c3 = zero;
    const double* col = P + i;
    for (Index j = 0; j < cols; ++j, col += rows) {
      const __m256d b = _mm256_broadcast_sd(x + j);
      c0 = _mm256_add_pd(c0, _mm256_mul_pd(_mm256_loadu_pd(col), b));
      c1 = _mm256_add_pd(c1, _mm256_mul_pd(_mm256_loadu_pd(col + 4), b));
      c2 = _mm256_add_pd(c2, _mm256_mul_pd(_mm256_loadu_pd(col + 8), b));
      c3 = _mm256_add_pd(c3, _mm256_mul_pd(_mm256_loadu_pd(col + 12), b));
    }
    _mm256_storeu_pd(y + i, _mm256_add_pd(c0, zero));
    _mm256_storeu_pd(y + i + 4, _mm256_add_pd(c1, zero));
    _mm256_storeu_pd(y + i + 8, _mm256_add_pd(c2, zero));
    _mm256_storeu_pd(y + i + 12, _mm256_add_pd(c3, zero));
  }
  for (; i + 8 <= rows; i += 8) {
    __m256d c0 = zero, c1 = zero;
    const double* col = P + i;
    for (Index j = 0; j < cols; ++j, col += rows) {
      const __m256d b = _mm256_broadcast_sd(x + j);
      c0 = _mm256_add_pd(c0, _mm256_mul_pd(_mm256_loadu_pd(col), b));
      c1 = _mm256_add_pd(c1, _mm256_mul_pd(_mm256_loadu_pd(col + 4), b));
    }
    _mm256_storeu_pd(y + i, _mm256_add_pd(c0, zero));
    _mm256_storeu_pd(y + i + 4, _mm256_add_pd(c1, zero));
  }
  for (; i + 4 <= rows; i += 4) {
    __m256d c0 = zero;
    const double* col = P + i;
    for (Index j = 0; j < cols; ++j, col += rows)
      c0 = _mm256_add_pd(c0, _mm256_mul_pd(_mm256_loadu_pd(col), _mm256_broadcast_sd(x + j)));
    _mm256_storeu_pd(y + i, _mm256_add_pd(c0, zero));
  }
  if (i < rows) {  // 1-3 rows: masked lanes (a masked load reads nothing beyond the panel)
    const long long left = static_cast<long long>(rows - i);
    const __m256i mask = _mm256_set_epi64x(left > 3 ? -1 : 0, left > 2 ? -1 : 0, left > 1 ? -1 : 0, -1);
    __m256d c0 = zero;
    const double* col = P + i;
    for (Index j = 0; j < cols; ++j, col += rows)
      c0 = _mm256_add_pd(c0, _mm256_mul_pd(_mm256_maskload_pd(col, mask), _mm256_broadcast_sd(x + j)));
    _mm256_maskstore_pd(y + i, mask, _mm256_add_pd(c0, zero));
  }
}

/// Whether this processor runs the AVX2 kernel (asked once).
bool structured_use_avx2() {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2;
}
#endif

}  // namespace

void structured_panel_product(const MatrixXd& P, const double* x, double* y, bool allow_simd) {
#if FORMPURSUIT_PANEL_AVX2
  if (allow_simd && structured_use_avx2()) {
    structured_panel_product_avx2(P.data(), P.rows(), P.cols(), x, y);
    return;
  }
#endif
  (void)allow_simd;
  Eigen::Map<VectorXd>(y, P.rows()).noalias() = P * Eigen::Map<const VectorXd>(x, P.cols());
}

PropagatorStructure PropagatorStructure::of(const SparseMatrixCSR& A) {
  if (A.rows() != A.cols()) throw std::invalid_argument("StructuredPropagator: A must be square");
  const Index n = A.rows();
  PropagatorStructure s;
  s.components = strongly_connected_components(A);
  std::vector<Index> component_of(static_cast<std::size_t>(n), -1);
  for (std::size_t c = 0; c < s.components.size(); ++c)
    for (Index v : s.components[c]) component_of[static_cast<std::size_t>(v)] = static_cast<Index>(c);
  // Sources: no row reads a column of another component.
  std::vector<char> source(s.components.size(), 1);
  for (Index i = 0; i < n; ++i)
    for (SparseMatrixCSR::InnerIterator it(A, i); it; ++it)
      if (it.value() != 0.0 && component_of[static_cast<std::size_t>(it.col())] != component_of[static_cast<std::size_t>(i)])
        source[static_cast<std::size_t>(component_of[static_cast<std::size_t>(i)])] = 0;
  std::vector<char> is_source_state(static_cast<std::size_t>(n), 0);
  for (std::size_t c = 0; c < s.components.size(); ++c)
    if (source[c]) {
      s.sources.push_back(c);
      for (Index v : s.components[c]) is_source_state[static_cast<std::size_t>(v)] = 1;
    }
  // Subsystems: weak components of the non-source states.
  std::vector<Index> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), Index{0});
  for (Index i = 0; i < n; ++i) {
    if (is_source_state[static_cast<std::size_t>(i)]) continue;
    for (SparseMatrixCSR::InnerIterator it(A, i); it; ++it) {
      const Index j = it.col();
      if (it.value() == 0.0 || is_source_state[static_cast<std::size_t>(j)]) continue;
      const Index a = find_root(parent, i), b = find_root(parent, j);
      if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
  }
  std::vector<Index> subsystem_of_root(static_cast<std::size_t>(n), -1);
  // Visiting the components in topological order puts each subsystem's states in that order.
  for (const auto& component : s.components) {
    if (is_source_state[static_cast<std::size_t>(component.front())]) continue;
    const auto root = static_cast<std::size_t>(find_root(parent, component.front()));
    if (subsystem_of_root[root] < 0) {
      subsystem_of_root[root] = static_cast<Index>(s.subsystems.size());
      s.subsystems.emplace_back();
    }
    Subsystem& w = s.subsystems[static_cast<std::size_t>(subsystem_of_root[root])];
    w.states.insert(w.states.end(), component.begin(), component.end());
    const Index end = static_cast<Index>(w.states.size());
    w.column_end.insert(w.column_end.end(), component.size(), end);
  }
  // Src(W): every state of each source SCC that W reads (a source's other states drive the
  // ones read: the closure needs the whole component).
  std::vector<char> mark(s.components.size(), 0);
  for (Subsystem& w : s.subsystems) {
    std::vector<Index> read;
    for (Index i : w.states)
      for (SparseMatrixCSR::InnerIterator it(A, i); it; ++it) {
        const auto j = static_cast<std::size_t>(it.col());
        const auto c = static_cast<std::size_t>(component_of[j]);
        if (it.value() != 0.0 && is_source_state[j] && !mark[c]) {
          mark[c] = 1;
          read.push_back(static_cast<Index>(c));
          w.inputs.insert(w.inputs.end(), s.components[c].begin(), s.components[c].end());
        }
      }
    for (Index c : read) mark[static_cast<std::size_t>(c)] = 0;
    std::sort(w.inputs.begin(), w.inputs.end());
  }
  return s;
}

Index PropagatorStructure::largest_block() const {
  Index largest = 0;
  for (std::size_t c : sources) largest = std::max<Index>(largest, static_cast<Index>(components[c].size()));
  for (const Subsystem& w : subsystems)
    largest = std::max<Index>(largest, static_cast<Index>(w.inputs.size() + w.states.size()));
  return largest;
}

StructuredPropagator::StructuredPropagator(const SparseMatrixCSR& A)
    : n_(A.rows()), A_(A), structure_(PropagatorStructure::of(A)) {
  A_.makeCompressed();
  gather_.resize(structure_.largest_block());
  result_.resize(structure_.largest_block());
}

StructuredPropagator::Blocks StructuredPropagator::compute(double h) const {
  Blocks b;
  b.h = h;
  std::vector<Index> position(static_cast<std::size_t>(n_), -1);
  for (std::size_t c : structure_.sources) {
    const MatrixXd M = dense_part(A_, structure_.components[c], position) * h;
    b.sources.push_back({M.size() == 1 ? MatrixXd::Constant(1, 1, std::exp(M(0, 0))) : MatrixXd(M.exp())});
  }
  // Subsystems whose A_SS h are equal entry for entry (the axes of the loop, "kron I3", when
  // their sources enter alike) have the same exponential: computed once, the same bits.
  std::vector<std::pair<MatrixXd, MatrixXd>> done;  // (A_SS h, expm(A_SS h))
  for (const auto& w : structure_.subsystems) {
    std::vector<Index> closure = w.inputs;  // S = Src(W), then W in topological order
    closure.insert(closure.end(), w.states.begin(), w.states.end());
    const MatrixXd Ah = dense_part(A_, closure, position) * h;
    std::size_t same = 0;
    while (same < done.size() && !(done[same].first.rows() == Ah.rows() && done[same].first.cols() == Ah.cols() &&
                                   done[same].first == Ah))
      ++same;
    if (same == done.size()) done.emplace_back(Ah, Ah.exp());  // scaling and squaring, Pade 13
    const MatrixXd& F = done[same].second;
    const Index inputs = static_cast<Index>(w.inputs.size()), m = static_cast<Index>(w.states.size());
    SubsystemBlocks blocks;
    for (Index r0 = 0; r0 < m; r0 += kPanelRows) {
      const Index rows = std::min(kPanelRows, m - r0);
      const Index cols = inputs + w.column_end[static_cast<std::size_t>(r0 + rows - 1)];
      blocks.panels.push_back({r0, F.block(inputs + r0, 0, rows, cols)});
    }
    b.subsystems.push_back(std::move(blocks));
  }
  return b;
}

bool StructuredPropagator::cached(double h, double same_step) const {
  return std::any_of(cache_.begin(), cache_.end(), [&](const auto& c) { return std::abs(h - c->h) <= same_step; });
}

bool StructuredPropagator::select(double h, double same_step) {
  for (const auto& c : cache_)
    if (std::abs(h - c->h) <= same_step) {
      current_ = c.get();
      return false;
    }
  cache_.push_back(std::make_unique<Blocks>(compute(h)));
  current_ = cache_.back().get();
  return true;
}

void StructuredPropagator::apply(const Eigen::Ref<const VectorXd>& x, Eigen::Ref<VectorXd> out) {
  if (!current_) throw std::logic_error("StructuredPropagator::apply: no step selected");
  const Blocks& b = *current_;
  for (std::size_t k = 0; k < b.sources.size(); ++k) {
    const auto& states = structure_.components[structure_.sources[k]];
    const MatrixXd& E = b.sources[k].E;
    if (states.size() == 1) {
      out(states[0]) = E(0, 0) * x(states[0]);
      continue;
    }
    const Index m = static_cast<Index>(states.size());
    for (Index r = 0; r < m; ++r) gather_(r) = x(states[static_cast<std::size_t>(r)]);
    structured_panel_product(E, gather_.data(), result_.data());
    for (Index r = 0; r < m; ++r) out(states[static_cast<std::size_t>(r)]) = result_(r);
  }
  for (std::size_t k = 0; k < b.subsystems.size(); ++k) {
    const auto& w = structure_.subsystems[k];
    const Index inputs = static_cast<Index>(w.inputs.size()), m = static_cast<Index>(w.states.size());
    for (Index r = 0; r < inputs; ++r) gather_(r) = x(w.inputs[static_cast<std::size_t>(r)]);
    for (Index r = 0; r < m; ++r) gather_(inputs + r) = x(w.states[static_cast<std::size_t>(r)]);
    for (const Panel& p : b.subsystems[k].panels)
      structured_panel_product(p.block, gather_.data(), result_.data() + p.first_row);
    for (Index r = 0; r < m; ++r) out(w.states[static_cast<std::size_t>(r)]) = result_(r);
  }
}

MatrixXd StructuredPropagator::dense() const {
  if (!current_) throw std::logic_error("StructuredPropagator::dense: no step selected");
  MatrixXd E = MatrixXd::Zero(n_, n_);
  for (std::size_t k = 0; k < current_->sources.size(); ++k) {
    const auto& states = structure_.components[structure_.sources[k]];
    for (std::size_t r = 0; r < states.size(); ++r)
      for (std::size_t c = 0; c < states.size(); ++c)
        E(states[r], states[c]) = current_->sources[k].E(static_cast<Index>(r), static_cast<Index>(c));
  }
  for (std::size_t k = 0; k < current_->subsystems.size(); ++k) {
    const auto& w = structure_.subsystems[k];
    const Index inputs = static_cast<Index>(w.inputs.size());
    for (const Panel& p : current_->subsystems[k].panels)
      for (Index r = 0; r < p.block.rows(); ++r)
        for (Index c = 0; c < p.block.cols(); ++c) {
          const Index col = c < inputs ? w.inputs[static_cast<std::size_t>(c)] : w.states[static_cast<std::size_t>(c - inputs)];
          E(w.states[static_cast<std::size_t>(p.first_row + r)], col) = p.block(r, c);
        }
  }
  return E;
}

namespace {

class StructuredExactIntegrator final : public Integrator {
 public:
  explicit StructuredExactIntegrator(const SparseMatrixCSR& A) : propagator_(A) {}

  std::string name() const override { return "expm"; }

  IntegrationResult integrate(const Eigen::Ref<const VectorXd>& x0, const std::vector<double>& times,
                              const Observer& observer) override {
    const Index n = propagator_.dim();
    if (x0.size() != n)
      throw std::invalid_argument("integrate: x0 has " + std::to_string(x0.size()) + " entries, A is " +
                                  std::to_string(n) + " square");
    if (times.empty()) throw std::invalid_argument("integrate: no output times");
    for (std::size_t k = 1; k < times.size(); ++k)
      if (!(times[k] > times[k - 1])) throw std::invalid_argument("integrate: output times must increase strictly");
    IntegrationResult result;
    propagator_.clear();
    // As the dense propagator: steps within a few ulp of t_end of each other are one h.
    const double same_step = 1e-12 * std::max(1.0, std::abs(times.back()));
    VectorXd x = x0, next(n);
    result.outputs = 1;
    if (!observer(0, times.front(), x)) { result.stopped_early = true; return result; }
    for (std::size_t k = 1; k < times.size(); ++k) {
      if (propagator_.select(times[k] - times[k - 1], same_step)) ++result.stats.expm_evaluations;
      propagator_.apply(x, next);
      x.swap(next);
      ++result.stats.steps;
      ++result.outputs;
      if (!observer(k, times[k], x)) { result.stopped_early = true; break; }
    }
    return result;
  }

 private:
  StructuredPropagator propagator_;
};

}  // namespace

std::unique_ptr<Integrator> make_structured_exact_integrator(const SparseMatrixCSR& A) {
  return std::make_unique<StructuredExactIntegrator>(A);
}

}  // namespace formpursuit
