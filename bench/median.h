// The median the benchmarks report: of an even count, the mean of the middle two; of none, NaN.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace kinema::bench {

inline double Median(std::vector<double> values) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

}  // namespace kinema::bench
