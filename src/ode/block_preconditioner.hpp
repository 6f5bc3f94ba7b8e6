#pragma once
// Block preconditioner: P = I - gamma A_kept, the part of M = I - gamma A that is block lower
// triangular in a grouping of the states (drone by drone), factored by KLU without fill.
// For GMRES on networks with cycles, where KLU on all of M fills superlinearly.

#include <klu.h>

#include <vector>

#include "formpursuit/numerics/sparse.hpp"
#include "ode/shifted_pattern.hpp"

namespace formpursuit::detail {

/// Keeps A(i, j) when group[j] <= group[i] (group -1: shared states such as the exosystem,
/// kept everywhere), drops the couplings from a later group into an earlier one. On an
/// acyclic network (every arc from a lower to a higher drone) nothing is dropped and P = M.
class BlockPreconditioner {
 public:
  /// @param group  one entry per state (A's dimension); empty: one group, P = M.
  /// @throws std::invalid_argument if group's size is neither 0 nor A's dimension.
  BlockPreconditioner(const SparseMatrixCSR& A, const std::vector<int>& group);
  ~BlockPreconditioner();
  BlockPreconditioner(const BlockPreconditioner&) = delete;
  BlockPreconditioner& operator=(const BlockPreconditioner&) = delete;

  /// Forms P for this gamma and factors it (analysis once, numeric refactorisation after).
  /// @throws NumericalError when KLU fails (singular P).
  void setup(double gamma);
  /// z = P^{-1} r (z may alias r). Requires a setup.
  void solve(const double* r, double* z);

  long factorisations() const { return factorisations_; }
  /// Entries of A dropped from P (0 on an acyclic network).
  long dropped() const { return pattern_.dropped; }

 private:
  int n_{0};
  ShiftedPattern<int> pattern_;  ///< I - gamma A_kept
  std::vector<double> p_values_;
  klu_common common_{};
  klu_symbolic* symbolic_{nullptr};
  klu_numeric* numeric_{nullptr};
  long factorisations_{0};
};

}  // namespace formpursuit::detail
