#pragma once
/// @file
/// The structured exact propagator of a constant linear ODE x' = A x: x_{k+1} = expm(A h) x_k
/// computed from the structure of A's sparsity instead of one dense n x n exponential.
///
/// The structure, found from A alone (no layout is assumed, so any state count per drone works):
///   - the strongly connected components (SCCs) of the dependency graph (i depends on j when
///     A(i, j) != 0) in a topological order, dependencies first: in that order A is block lower
///     triangular (Tarjan's algorithm);
///   - the *source* SCCs: components no row of which reads a column outside it. They are
///     autonomous (x_s' = A_ss x_s: the exosystem, the formation generators Phi_i), so
///     expm(A h) restricted to them is expm(A_ss h);
///   - the *subsystems*: the weakly connected components of the graph with the sources removed.
///     A path between two non-source states never runs through a source (nothing enters a
///     source), so a subsystem W depends on nothing but itself and the sources that write into
///     it, Src(W). For the loop these are the three axes (every coupling is "kron I3" except the
///     formation generators, which are sources and only drive), and within one axis the drones
///     in the graph's topological order.
///
/// The set S = Src(W) u W is closed under dependencies, so x_S' = A_SS x_S exactly and
///   expm(A h)[W, :] = expm(A_SS h)[W rows, S columns]   (zero outside S),
/// which one small dense exponential (Eigen's scaling and squaring, Pade 13: Higham 2005) gives
/// exactly to rounding. Each row block is then applied densely, cut into panels of rows whose
/// columns stop at the end of the last row's SCC (the topological order makes every panel a
/// prefix of W, plus Src(W)): the zeros above the block diagonal are not multiplied.
///
/// Cost per distinct step h: sum over subsystems of |S|^3 (paper scenario: three of 48-52
/// states instead of one of 144), and per step about nnz(expm(A h)) multiply-adds.

#include <Eigen/Dense>
#include <memory>
#include <vector>

#include "formpursuit/numerics/sparse.hpp"
#include "formpursuit/ode/integrate.hpp"

namespace formpursuit {

/// The structure of A's sparsity (see the file comment).
struct PropagatorStructure {
  /// The SCCs in topological order (dependencies first); each lists its states ascending.
  std::vector<std::vector<Eigen::Index>> components;
  /// Indices into `components` of the source SCCs.
  std::vector<std::size_t> sources;
  /// One subsystem W: its states in topological order (SCC by SCC) and the source states it
  /// reads (Src(W), ascending).
  struct Subsystem {
    std::vector<Eigen::Index> states;
    std::vector<Eigen::Index> inputs;
    /// For each state of `states`: one past the position (in `states`) of the last state of
    /// its SCC (the columns of W its row of expm(A h) can be nonzero in).
    std::vector<Eigen::Index> column_end;
  };
  std::vector<Subsystem> subsystems;

  /// Finds the structure of A (entries that are exactly 0 are no dependency).
  /// @throws std::invalid_argument unless A is square.
  static PropagatorStructure of(const SparseMatrixCSR& A);
  /// The largest dense exponential the propagator takes: max over subsystems of |Src(W)| + |W|
  /// and over sources of their size.
  Eigen::Index largest_block() const;
};

/// expm(A h) x for one A, per step size h: the blocks of one h are computed once and kept
/// (cache per distinct h, like the dense propagator).
class StructuredPropagator {
 public:
  /// @throws std::invalid_argument unless A is square.
  explicit StructuredPropagator(const SparseMatrixCSR& A);

  Eigen::Index dim() const { return n_; }
  const PropagatorStructure& structure() const { return structure_; }

  /// Selects the step h (computing its blocks unless a cached h is within `same_step` of it);
  /// returns true when the blocks were computed now.
  bool select(double h, double same_step = 0.0);
  /// out = expm(A h) x for the selected h; x and out must not alias.
  /// @throws std::logic_error if no step was selected.
  void apply(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> out);
  /// True when a cached step is within `same_step` of h (select(h, same_step) computes nothing).
  bool cached(double h, double same_step = 0.0) const;
  /// The number of cached steps.
  std::size_t cached_steps() const { return cache_.size(); }
  /// Forgets every cached step.
  void clear() { cache_.clear(); current_ = nullptr; }
  /// expm(A h) as a dense matrix (for tests): the blocks of the selected h, zeros elsewhere.
  Eigen::MatrixXd dense() const;

 private:
  struct Panel {
    Eigen::Index first_row{0};   ///< position in the subsystem's states
    Eigen::MatrixXd block;       ///< rows x (|inputs| + column prefix of W)
  };
  struct SubsystemBlocks {
    std::vector<Panel> panels;
  };
  struct SourceBlock {
    Eigen::MatrixXd E;  ///< expm(A_ss h)
  };
  struct Blocks {
    double h{0.0};
    std::vector<SourceBlock> sources;
    std::vector<SubsystemBlocks> subsystems;
  };
  Blocks compute(double h) const;

  Eigen::Index n_{0};
  SparseMatrixCSR A_;
  PropagatorStructure structure_;
  std::vector<std::unique_ptr<Blocks>> cache_;
  const Blocks* current_{nullptr};
  Eigen::VectorXd gather_, result_;  // workspaces, sized to the largest block
};

/// y = P x for a dense panel P (rows x cols, column-major) and x of P.cols() entries; y must
/// not alias x. On an x86-64 processor with AVX2 (asked at run time, unless `allow_simd` is
/// false) a 4-wide kernel without FMA, bit-identical to Eigen's `y.noalias() = P * x` of the
/// portable (SSE2) build: each y_i is the same in-order sum of rounded products; else Eigen's.
void structured_panel_product(const Eigen::MatrixXd& P, const double* x, double* y, bool allow_simd = true);

/// The exact propagator on the structure (StructuredPropagator): the same contract and name
/// ("expm") as make_exact_integrator, exact to rounding, without the dense n x n exponential
/// and mat-vec. Statistics: steps = output steps, expm_evaluations = distinct steps h.
/// @throws std::invalid_argument unless A is square.
std::unique_ptr<Integrator> make_structured_exact_integrator(const SparseMatrixCSR& A);

}  // namespace formpursuit
