#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

namespace obsfm {

using ImagePair = std::pair<uint32_t, uint32_t>;  // first < second

// COLMAP 3.8's spatial matcher as a baseline: each image is paired with its
// k nearest camera positions within max_distance (defaults of
// SpatialMatchingOptions: 50 neighbours, 100 m, ignore_z).
struct KnnPairOptions {
  int max_num_neighbors = 50;
  double max_distance = 100.0;  // metres
  bool ignore_z = true;

  void Check() const;  // throws std::invalid_argument
};

// Unique pairs, sorted.
std::vector<ImagePair> KnnPairs(const std::vector<Eigen::Vector3d>& positions,
                                const KnnPairOptions& options);

// All n (n - 1) / 2 pairs, sorted.
std::vector<ImagePair> ExhaustivePairs(uint32_t num_images);

}  // namespace obsfm
