#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace obsfm {

// The pairs of a match graph split among `parts` workers so that each
// worker needs few images at a time and each image's features reach few
// workers: the images in reverse Cuthill-McKee order (Boost; for a flight
// this runs strip by strip, and a pair's two images lie close in it), each
// pair placed at the earlier of its images, the order cut into `parts`
// contiguous ranges of (nearly) equal pair counts. Within a part the pairs
// run in that order, so an image is needed over a short stretch of its
// worker's list (cluster feature residency).
struct PairPartition {
  // Indices into the pairs given, one list per part, in matching order.
  std::vector<std::vector<size_t>> pairs_of_part;
  // Images whose features go to more than one part (the cut).
  size_t images_shared = 0;
};

PairPartition PartitionPairs(
    const std::vector<std::pair<int64_t, int64_t>>& pairs, int parts);

}  // namespace obsfm
