#pragma once
/// @file
/// Affine matrix families M(s) = M0 + s M1 and the two questions every stability stage asks of
/// them (robust: Abar_ci(w) = A0 + w E; analyze: the theta-error blocks J - mu lambda f pi):
///   - where, for real s, can an eigenvalue of M(s) lie on the imaginary axis
///     (imaginary_axis_crossings), and
///   - what is the spectral abscissa at one s, fast (AbscissaEvaluator).
///
/// Crossings. An eigenvalue l of M(s) is on the imaginary axis iff l + conj(l) = 0, i.e. iff
/// the Kronecker sum M(s) (+) conj(M(s)) = M(s) kron I + I kron conj(M(s)), whose eigenvalues
/// are l_i + conj(l_j), is singular. That sum is again affine in s, (M0 (+) conj M0) +
/// s (M1 (+) conj M1) (for real s), so the candidates are the real finite generalised
/// eigenvalues of the pencil (M0 (+) conj M0, -(M1 (+) conj M1)). A real eigenvalue through 0
/// (det M(s) = 0) is also found, more accurately, by the small pencil (M0, -M1), which is
/// therefore included too. For a real family conj M = M and the sum is the bialternate-type
/// A (+) A of docs/robustness.md.

#include <Eigen/Dense>
#include <complex>
#include <vector>

namespace formpursuit {

/// A real affine matrix family A(w) = A0 + w E (square, equal sizes).
struct AffineFamily {
  Eigen::MatrixXd A0;
  Eigen::MatrixXd E;
  Eigen::MatrixXd at(double w) const { return A0 + w * E; }
};

/// A complex affine matrix family M(s) = M0 + s M1 of a real parameter s.
struct ComplexAffineFamily {
  Eigen::MatrixXcd M0;
  Eigen::MatrixXcd M1;
  Eigen::MatrixXcd at(double s) const { return M0 + s * M1; }
};

/// The rule by which a computed generalised eigenvalue s = alpha / beta counts as a real, finite
/// crossing: |beta| >= 1e-300 (below, the eigenvalue is infinite: no finite crossing), s finite,
/// and |Im s| <= 1e-6 (1 + |Re s|). Why 1e-6: a crossing of a conjugate pair +-j omega makes the
/// Kronecker sum singular twice (l_i + conj l_j and l_j + conj l_i), and a double root, like a
/// touching point of the abscissa, splits under rounding into a complex pair of relative size
/// ~ sqrt(eps) = 1.5e-8; 1e-6 accepts those with a factor ~70 to spare. An extra, spurious cut
/// only costs the caller one more test point; a missing one would be an error.
inline constexpr double kCrossingImaginaryTolerance = 1e-6;

/// Every real s at which some eigenvalue of A0 + s E may lie on the imaginary axis: the real
/// finite generalised eigenvalues of (A0, -E) and of (A0 (+) A0, -(E (+) E)), by the real QZ
/// algorithm (LAPACK dggev: cheaper, and conjugate pairs stay exactly paired), accepted by the
/// rule of kCrossingImaginaryTolerance; sorted ascending, duplicates kept.
/// @throws NumericalError if dggev fails (its info code is in the message).
std::vector<double> imaginary_axis_crossings(const AffineFamily& family);

/// The same for a complex family M0 + s M1, s real: the pencils (M0, -M1) and
/// (M0 (+) conj M0, -(M1 (+) conj M1)) by the complex QZ algorithm (LAPACK zggev), the same
/// acceptance rule; sorted ascending, duplicates kept.
/// @throws NumericalError if zggev fails.
std::vector<double> imaginary_axis_crossings(const ComplexAffineFamily& family);

/// Spectral abscissa of a block-diagonal affine family, max over its blocks, fast enough for
/// Monte Carlo. A block whose E has rank <= 1 (every Abar_ci block: E = -e_v e_v^T) is stored
/// once in Hessenberg form, Q^T A(w) Q = H0 + w e_1 r^T (Q e_1 spans the range of E), which is
/// still upper Hessenberg, so an evaluation is only an eigenvalue-only double-shift QR
/// iteration (EISPACK hqr; Eigen's RealSchur if it does not converge). Other blocks are
/// evaluated with Eigen's EigenSolver. Immutable after construction: safe to share between
/// threads.
class AbscissaEvaluator {
 public:
  AbscissaEvaluator() = default;
  /// @throws std::invalid_argument if a block is not square or A0 and E differ in size.
  explicit AbscissaEvaluator(std::vector<AffineFamily> blocks);

  /// max over blocks of max Re sigma(A0 + w E); -inf without blocks.
  /// @throws NumericalError if the QR iteration does not converge.
  double abscissa(double w) const;
  /// All eigenvalues of the family at w (block by block, unsorted).
  std::vector<std::complex<double>> eigenvalues(double w) const;
  const std::vector<AffineFamily>& blocks() const { return blocks_; }
  /// Order of the whole family (sum of the block sizes).
  Eigen::Index size() const;

 private:
  struct Prepared {
    bool rank_one{false};
    Eigen::MatrixXd H0;  ///< Q^T A0 Q, upper Hessenberg (rank_one only)
    Eigen::RowVectorXd r;  ///< first row of Q^T E Q (rank_one only; the other rows vanish)
  };
  std::vector<AffineFamily> blocks_;
  std::vector<Prepared> prepared_;
};

}  // namespace formpursuit
