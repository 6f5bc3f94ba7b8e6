#include "block_preconditioner.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "formpursuit/errors.hpp"

namespace formpursuit::detail {

BlockPreconditioner::BlockPreconditioner(const SparseMatrixCSR& A, const std::vector<int>& group)
    : n_(static_cast<int>(A.rows())) {
  if (!group.empty() && static_cast<Eigen::Index>(group.size()) != A.rows())
    throw std::invalid_argument("BlockPreconditioner: one group per state expected");
  auto group_of = [&](Eigen::Index k) { return group.empty() ? 0 : group[static_cast<std::size_t>(k)]; };
  row_ptr_.assign(static_cast<std::size_t>(n_) + 1, 0);
  diag_pos_.assign(static_cast<std::size_t>(n_), -1);
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    bool diag_done = false;
    auto push = [&](Eigen::Index j, double v) {
      if (j == i) diag_pos_[static_cast<std::size_t>(i)] = static_cast<int>(col_idx_.size());
      col_idx_.push_back(static_cast<int>(j));
      a_values_.push_back(v);
    };
    for (SparseMatrixCSR::InnerIterator it(A, i); it; ++it) {  // sorted columns; the diagonal merged in place
      if (!diag_done && it.col() >= i) {
        if (it.col() > i) push(i, 0.0);
        diag_done = true;
      }
      if (group_of(it.col()) > group_of(i)) {
        ++dropped_;
        continue;
      }
      push(it.col(), it.value());
    }
    if (!diag_done) push(i, 0.0);
    row_ptr_[static_cast<std::size_t>(i) + 1] = static_cast<int>(col_idx_.size());
  }
  p_values_.resize(a_values_.size());
  klu_defaults(&common_);
}

BlockPreconditioner::~BlockPreconditioner() {
  if (numeric_) klu_free_numeric(&numeric_, &common_);
  if (symbolic_) klu_free_symbolic(&symbolic_, &common_);
}

void BlockPreconditioner::setup(double gamma) {
  for (std::size_t k = 0; k < a_values_.size(); ++k) p_values_[k] = -gamma * a_values_[k];
  for (int k : diag_pos_) p_values_[static_cast<std::size_t>(k)] += 1.0;
  // The CSR arrays read as CSC are P^T: KLU factors P^T, and klu_tsolve then solves with P.
  int* ap = row_ptr_.data();
  int* ai = col_idx_.data();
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
