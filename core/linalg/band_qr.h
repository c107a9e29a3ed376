// Band least squares by Givens rotations: min |M x - b|^2 for an M whose rows each have at most
// w + 1 consecutive non-zero values, solved from M = Q R without forming M^T M (Lawson & Hanson,
// "Solving Least Squares Problems", ch. 27, sequential accumulation), in Gentleman's
// square-root-free form (Gentleman 1973, "Least squares computations by Givens transformations
// without square roots", J. Inst. Maths Applics 12: 329-336): R = D^1/2 U with U unit upper
// triangular, each row added with a weight, one division a rotation and no square root.
//
// Why not the normal equations (BandLdlt): they square M's condition number. Penalized least
// squares stacks M = [W^1/2; lambda^1/2 D]; at a large lambda, or where a gap leaves a stretch to
// the penalty alone, cond(M^T M) reaches 1e16 and a Cholesky solve returns a line filled off by
// whole units (Whittaker, d = 3, lambda = 3.4e8, 180 missing frames at a clip's end: 7.2 of 102).
// R carries cond(M) only: the same fill is right to 1e-9.
#ifndef SMOOTHD_CORE_LINALG_BAND_QR_H_
#define SMOOTHD_CORE_LINALG_BAND_QR_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "absl/types/span.h"
#include "core/linalg/band_ldlt.h"

namespace smoothd {

class BandQr {
 public:
  // n unknowns, upper half-bandwidth w of R, k right-hand sides; R = 0, Q^T b = 0.
  BandQr(int64_t n, int w, int64_t k);

  // Back to R = 0, Q^T b = 0, now with k right-hand sides, keeping the storage (a search
  // factors one system per lambda).
  void Reset(int64_t k);

  // Adds the row weight^1/2 (values, rhs): `values` at columns first, first + 1, ... (at most
  // w + 1 of them, within the n columns), right-hand sides rhs[0..k) or zeros when rhs is null.
  // A weight that is not > 0 adds nothing. Rows may come in any order. A row that meets an
  // empty row of R fills it (a division, no rotation); one that comes in order of first
  // column costs at most w + 1 rotations. Out of order, a row can be rotated down the whole
  // band: callers keep R's next rows empty or narrow (whittaker.cc, pspline.cc).
  void AddRow(int64_t first, absl::Span<const double> values, const double* rhs, double weight);

  // x (n rows of k values, row-major) = R^-1 Q^T b: the least-squares solution. False, x
  // untouched, when some R(j, j)^2 <= pivot_floor (M is rank-deficient, or numerically so).
  bool Solve(double pivot_floor, double* x) const;

  // M^T M = R^T R = U^T D U as L D L^T (L = U^T), for BandLdlt::InverseBand; nullopt as for
  // Solve.
  std::optional<BandLdlt> Ldlt(double pivot_floor) const;

  // What stands for the rows added so far: row j of U, U(j, j .. j + w) (0 past column n - 1),
  // with weight D(j) = R(j, j)^2 and right-hand sides row j of D^-1/2 Q^T b. Added on to
  // another system, they give it the same least-squares solution as those rows.
  double pivot(int64_t j) const { return d_[static_cast<size_t>(j)]; }
  const double* u_row(int64_t j) const { return u_.data() + j * (w_ + 1); }
  const double* rhs_row(int64_t j) const { return rhs_.data() + j * k_; }

 private:
  bool FullRank(double pivot_floor) const;

  int64_t n_;
  int w_;
  int64_t k_;
  std::vector<double> d_;    // D(j); 0 while row j is empty.
  std::vector<double> u_;    // u_[j * (w + 1) + e] = U(j, j + e); U(j, j) = 1 once set.
  std::vector<double> rhs_;  // D^-1/2 Q^T b, n rows of k.
  // Scratch for AddRow: the row being rotated in (a window of w + 1 columns) and its k values.
  std::vector<double> row_, row_rhs_;
};

}  // namespace smoothd

#endif  // SMOOTHD_CORE_LINALG_BAND_QR_H_
