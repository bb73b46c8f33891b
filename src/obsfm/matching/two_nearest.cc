#include "obsfm/matching/two_nearest.h"

#include <algorithm>
#include <cmath>

namespace obsfm {
namespace {

// The best neighbour's index, or -1 when it fails the distance or the ratio
// test (on angular distances, as COLMAP; `candidates`: the size of the set
// searched, the ratio needing two).
int Accept(const MatchingOptions& options, const TwoNearest& b,
           size_t candidates) {
  constexpr float kUnit = 512.0f * 512.0f;
  if (b.index < 0) return -1;
  const double dist1 = std::acos(std::clamp(b.first / kUnit, -1.0f, 1.0f));
  const double dist2 = std::acos(std::clamp(b.second / kUnit, -1.0f, 1.0f));
  if (dist1 > options.max_distance) return -1;
  if (candidates > 1 && dist1 >= options.max_ratio * dist2) return -1;
  return b.index;
}

}  // namespace

void TwoNearest::Merge(const TwoNearest& other) {
  // The second of the union is the larger of both seconds and the smaller
  // first; the first's index the lower one where both firsts are equal.
  const float second_of_union =
      std::max({second, other.second, std::min(first, other.first)});
  if (other.first > first || (other.first == first && other.index >= 0 &&
                              (index < 0 || other.index < index))) {
    index = other.index;
  }
  first = std::max(first, other.first);
  second = second_of_union;
}

FeatureMatches MatchesFromNeighbours(const MatchingOptions& options,
                                     const std::vector<TwoNearest>& rows,
                                     const std::vector<TwoNearest>& cols) {
  FeatureMatches matches;
  for (size_t i = 0; i < rows.size(); ++i) {
    const int j = Accept(options, rows[i], cols.size());
    if (j < 0) continue;
    if (options.cross_check &&
        Accept(options, cols[j], rows.size()) != static_cast<int>(i)) {
      continue;
    }
    matches.push_back({static_cast<uint32_t>(i), static_cast<uint32_t>(j)});
    if (matches.size() >= static_cast<size_t>(options.max_num_matches)) break;
  }
  return matches;
}

}  // namespace obsfm
