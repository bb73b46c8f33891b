#pragma once

#include <algorithm>
#include <vector>

namespace obsfm {

// The median of the values (the upper one of an even count; 0 for none),
// by a partial sort of the copy.
inline double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  return values[mid];
}

}  // namespace obsfm
