#include "ode/block_preconditioner.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "formpursuit/core/errors.hpp"

namespace formpursuit::detail {

namespace {

const SparseMatrixCSR& checked(const SparseMatrixCSR& A, const std::vector<int>& group) {
  if (!group.empty() && static_cast<Eigen::Index>(group.size()) != A.rows())
    throw std::invalid_argument("BlockPreconditioner: one group per state expected");
  return A;
}

}  // namespace

BlockPreconditioner::BlockPreconditioner(const SparseMatrixCSR& A, const std::vector<int>& group)
    : n_(static_cast<int>(A.rows())),
      pattern_(checked(A, group), [&group](Eigen::Index i, Eigen::Index j) {
        return group.empty() || group[static_cast<std::size_t>(j)] <= group[static_cast<std::size_t>(i)];
      }) {
  p_values_.resize(pattern_.nonzeros());
  klu_defaults(&common_);
}

BlockPreconditioner::~BlockPreconditioner() {
  if (numeric_) klu_free_numeric(&numeric_, &common_);
  if (symbolic_) klu_free_symbolic(&symbolic_, &common_);
}

void BlockPreconditioner::setup(double gamma) {
  pattern_.shifted_values(gamma, p_values_.data());
  // The CSR arrays read as CSC are P^T: KLU factors P^T, and klu_tsolve then solves with P.
  int* ap = pattern_.row_ptr.data();
  int* ai = pattern_.col_idx.data();
  if (!symbolic_) {
    symbolic_ = klu_analyze(n_, ap, ai, &common_);
    if (!symbolic_) throw NumericalError("klu_analyze failed on the preconditioner (status " + std::to_string(common_.status) + ")");
  }
  if (numeric_ && klu_refactor(ap, ai, p_values_.data(), symbolic_, numeric_, &common_)) {
    ++factorisations_;
    return;
  }
  if (numeric_) klu_free_numeric(&numeric_, &common_);  // refactor failed: pivot afresh
  numeric_ = klu_factor(ap, ai, p_values_.data(), symbolic_, &common_);
  if (!numeric_)
    throw NumericalError("klu_factor failed on the preconditioner I - gamma A_kept (status " +
                         std::to_string(common_.status) + ", gamma " + std::to_string(gamma) + ")");
  ++factorisations_;
}

void BlockPreconditioner::solve(const double* r, double* z) {
  if (!numeric_) throw std::logic_error("BlockPreconditioner::solve before setup");
  if (z != r) std::copy(r, r + n_, z);
  if (!klu_tsolve(symbolic_, numeric_, n_, 1, z, &common_))
    throw NumericalError("klu_tsolve failed in the preconditioner (status " + std::to_string(common_.status) + ")");
}

}  // namespace formpursuit::detail
