#include "core/linalg/difference_penalty.h"

#include <cstddef>
#include <utility>

namespace smoothd {

std::vector<double> DifferenceCoefficients(int order) {
  std::vector<double> row = {1.0};
  for (int k = 0; k < order; ++k) {  // Convolve with {-1, 1}.
    std::vector<double> next(row.size() + 1, 0.0);
    for (std::size_t i = 0; i < row.size(); ++i) {
      next[i] -= row[i];
      next[i + 1] += row[i];
    }
    row = std::move(next);
  }
  return row;
}

namespace {

// The Lagrange weights at t of the polynomial through nodes 0 .. order - 1.
void ContinuationWeights(int order, double t, double* weights) {
  for (int j = 0; j < order; ++j) {
    double l = 1.0;
    for (int i = 0; i < order; ++i) {
      if (i != j) l *= (t - i) / static_cast<double>(j - i);
    }
    weights[j] = l;
  }
}

}  // namespace

void ContinueEnds(int order, int64_t first, int64_t last, int64_t width, absl::Span<double> rows) {
  const int64_t n = static_cast<int64_t>(rows.size()) / width;
  std::vector<double> lagrange(static_cast<std::size_t>(order));
  for (int64_t j = 0; j < n; ++j) {
    if (j >= first && j <= last) continue;
    const int64_t from = j < first ? first : last - order + 1;
    ContinuationWeights(order, static_cast<double>(j - from), lagrange.data());
    for (int64_t c = 0; c < width; ++c) {
      double sum = 0.0;
      for (int e = 0; e < order; ++e)
        sum += lagrange[static_cast<std::size_t>(e)] *
               rows[static_cast<std::size_t>((from + e) * width + c)];
      rows[static_cast<std::size_t>(j * width + c)] = sum;
    }
  }
}

void AddDifferencePenalty(std::vector<double>& band, int64_t n, int w, int order, double lambda) {
  const std::vector<double> d = DifferenceCoefficients(order);
  const int64_t stride = w + 1;
  for (int64_t r = 0; r + order < n; ++r) {  // Row r of D_k touches unknowns r .. r + k.
    for (int a = 0; a <= order; ++a) {
      for (int b = 0; b <= a; ++b) {
        band[static_cast<std::size_t>((r + b) * stride + (a - b))] +=
            lambda * d[static_cast<std::size_t>(a)] * d[static_cast<std::size_t>(b)];
      }
    }
  }
}

}  // namespace smoothd
