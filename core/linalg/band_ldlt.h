// L D L^T factorization of a symmetric positive-definite band matrix, and solves with many
// right-hand sides stored row-major (one row per unknown, the right-hand sides contiguous).
//
// Hand-written rather than Eigen's SimplicialLDLT because the B-spline's right-hand sides are
// row-major (control points x channels): here a solve walks them row by row with contiguous
// vector updates and no transposing copies; bench/core_bench's BM_BandSolve* compare the two
// side by side: 6-10x faster for 1 to 132 channels, 10^3 to 10^5 control points.
#ifndef SMOOTHD_CORE_LINALG_BAND_LDLT_H_
#define SMOOTHD_CORE_LINALG_BAND_LDLT_H_

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace smoothd {

class BandLdlt {
 public:
  // `band` holds the lower band of the n x n matrix A with half-bandwidth w:
  // band[j * (w + 1) + d] = A(j + d, j), d = 0..w (entries past the matrix are ignored).
  // Fails (nullopt) when a pivot is not above `pivot_floor`: A is singular or numerically so.
  static std::optional<BandLdlt> Factor(std::vector<double> band, int64_t n, int w,
                                        double pivot_floor);

  // From factors computed elsewhere (BandQr::Ldlt): factor[j * (w + 1)] = D(j) > 0 and
  // factor[j * (w + 1) + d] = L(j + d, j) for d >= 1.
  static BandLdlt FromFactor(std::vector<double> factor, int64_t n, int w) {
    return BandLdlt(std::move(factor), n, w);
  }

  // Solves A X = B in place: b is n rows of k values, row-major.
  void Solve(double* b, int64_t k) const;

  int64_t size() const { return n_; }
  int bandwidth() const { return w_; }

  // The lower band of A^-1 (same layout as the input band): the entries of the inverse within
  // the bandwidth, in O(n w^2) without forming the inverse (Takahashi, Fagan and Chen, 1973; the
  // "selected inverse"). Its diagonal is what the trace of a hat matrix needs (GCV, LOO).
  std::vector<double> InverseBand() const;

 private:
  BandLdlt(std::vector<double> factor, int64_t n, int w)
      : factor_(std::move(factor)), n_(n), w_(w) {}

  // factor_[j * (w + 1)] = D(j); factor_[j * (w + 1) + d] = L(j + d, j) for d >= 1.
  std::vector<double> factor_;
  int64_t n_;
  int w_;
};

}  // namespace smoothd

#endif  // SMOOTHD_CORE_LINALG_BAND_LDLT_H_
