// The difference penalty of Eilers & Marx's P-spline and Eilers' Whittaker smoother (both
// cited by the paper): lambda |D_k c|^2, D_k the k-th order difference matrix, whose rows are
// the binomial coefficients (-1)^(k - i) C(k, i).
#ifndef SMOOTHD_CORE_LINALG_DIFFERENCE_PENALTY_H_
#define SMOOTHD_CORE_LINALG_DIFFERENCE_PENALTY_H_

#include <cstdint>
#include <vector>

#include "absl/types/span.h"

namespace smoothd {

constexpr int kMaxDifferenceOrder = 4;

// The k + 1 coefficients of a row of D_k, e.g. {1, -2, 1} for k = 2.
std::vector<double> DifferenceCoefficients(int order);

// The null space of D_k (k >= 1) is the polynomials of degree < k. Fills rows 0 .. first - 1
// and last + 1 .. n - 1 of `rows` (n rows of `width` values, row-major) with the polynomial of
// degree < k through rows first .. first + k - 1, or last - k + 1 .. last, column by column:
// what continues a penalized fit past its first and last sample, where only the penalty acts
// and can be made 0 (whittaker.cc, pspline.cc). Needs last - first + 1 >= k.
void ContinueEnds(int order, int64_t first, int64_t last, int64_t width, absl::Span<double> rows);

// Adds lambda D_k^T D_k (n unknowns) to a lower band of half-bandwidth w >= k, laid out as
// BandLdlt's: band[j * (w + 1) + d] = A(j + d, j). 0 <= k <= kMaxDifferenceOrder; with n <= k
// the penalty is empty.
void AddDifferencePenalty(std::vector<double>& band, int64_t n, int w, int order, double lambda);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_LINALG_DIFFERENCE_PENALTY_H_
