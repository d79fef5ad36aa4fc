#pragma once

// palm's one quantile: the nearest-rank definition, the smallest value with at least a fraction
// q of the values at or below it (q = 1: the maximum). Used by every report palm prints: loop
// statistics, run summaries, benchmarks.

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace palm::core {

/// Index of the q-quantile in n sorted values (n > 0, q in [0, 1]).
inline std::size_t QuantileIndex(std::size_t n, double q) {
  const double rank = std::ceil(q * static_cast<double>(n));
  const std::size_t i = rank < 1.0 ? 0 : static_cast<std::size_t>(rank) - 1;
  return std::min(i, n - 1);
}

/// The q-quantile of sorted values; 0 for none.
template <class Sorted>
double QuantileOfSorted(const Sorted& sorted, double q) {
  if (sorted.empty()) return 0.0;
  return static_cast<double>(sorted[QuantileIndex(sorted.size(), q)]);
}

/// The q-quantile of [begin, end), reordering it (nth_element; no allocation); 0 for none.
template <class It>
double QuantileInPlace(It begin, It end, double q) {
  const auto n = static_cast<std::size_t>(end - begin);
  if (n == 0) return 0.0;
  It it = begin + static_cast<long>(QuantileIndex(n, q));
  std::nth_element(begin, it, end);
  return static_cast<double>(*it);
}

}  // namespace palm::core
