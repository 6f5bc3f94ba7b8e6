// ShiftedPattern::a_product: the CVODE right-hand side computed from the pattern of
// M = I - gamma A (LinearOde keeps no copy of A) must have the bits of Eigen's A * x.
#include <gtest/gtest.h>

#include <cstring>
#include <limits>

#include "formpursuit/design/design.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/network/graph.hpp"
#include "ode/shifted_pattern.hpp"

namespace formpursuit {
namespace {

/// f from the pattern against f = A * x, compared with memcmp (the same operations in the
/// same order, so no tolerance: any reordering or an extra 0 * x_i term would show).
void expect_same_bits_as_eigen(const SparseMatrixCSR& A, const Eigen::VectorXd& x) {
  const detail::ShiftedPattern<long> pattern(A, [](Eigen::Index, Eigen::Index) { return true; });
  Eigen::VectorXd reference(A.rows());
  reference.noalias() = A * x;
  Eigen::VectorXd f = Eigen::VectorXd::Constant(A.rows(), std::numeric_limits<double>::quiet_NaN());
  pattern.a_product(x.data(), f.data());
  EXPECT_EQ(std::memcmp(f.data(), reference.data(), sizeof(double) * static_cast<std::size_t>(f.size())), 0);
}

TEST(ShiftedPattern, ProductHasTheBitsOfEigensProduct) {
  GenerateOptions g;
  g.drones = 40;
  g.seers = 4;
  g.seed = 3;
  const Scenario scenario = generate_scenario(g);
  const ClosedLoopSystem system(scenario, analyze_graph(scenario), design_network(scenario), Coordinates::physical);
  const SparseMatrixCSR& A = system.A();
  Eigen::VectorXd x = Eigen::VectorXd::Random(A.rows()) * 100.0;
  expect_same_bits_as_eigen(A, x);
  // An infinite state whose row has no stored diagonal: an added 0 * inf would give NaN.
  Eigen::Index no_diagonal = -1;
  for (Eigen::Index i = 0; i < A.rows() && no_diagonal < 0; ++i)
    if (A.coeff(i, i) == 0.0) no_diagonal = i;
  ASSERT_GE(no_diagonal, 0);
  x(no_diagonal) = std::numeric_limits<double>::infinity();
  // Only rows that do not read x(no_diagonal) stay finite; the comparison is bitwise anyway.
  expect_same_bits_as_eigen(A, x);
}

TEST(ShiftedPattern, ProductKeepsStoredZerosAndNegativeZeroSums) {
  // Row 0: a stored zero diagonal and -0 products (sum -0 -> Eigen gives +0); row 1: no
  // diagonal; row 2: empty; an uncompressed matrix is read the same way.
  SparseMatrixCSR A(3, 3);
  A.insert(0, 0) = 0.0;
  A.insert(0, 1) = -1.0;
  A.insert(1, 0) = 2.0;
  A.insert(1, 2) = 3.0;
  Eigen::VectorXd x(3);
  x << std::numeric_limits<double>::infinity(), 0.0, -0.0;
  // Row 0 reads 0 * inf = NaN from its stored zero, as Eigen does.
  expect_same_bits_as_eigen(A, x);
  x << 1.0, 0.0, 5.0;
  expect_same_bits_as_eigen(A, x);
  A.makeCompressed();
  expect_same_bits_as_eigen(A, x);
}

}  // namespace
}  // namespace formpursuit
