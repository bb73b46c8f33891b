#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "obsfm/io/database.h"
#include "obsfm/sfm/reconstruction.h"

namespace obsfm {

// Feature tracks: the connected sets of verified matches across images.
struct Tracks {
  std::vector<std::vector<TrackElement>> tracks;
  // Per image id, per feature: its track index, or -1.
  std::map<int64_t, std::vector<int32_t>> feature_track;
  // Matches not joined because their track would get two features of one
  // image (one of them is a wrong match).
  size_t refused_matches = 0;

  int32_t TrackOf(int64_t image_id, uint32_t point2D_idx) const {
    auto it = feature_track.find(image_id);
    return it == feature_track.end() ? -1 : it->second.at(point2D_idx);
  }
};

// The two-view configurations whose inliers the mapper uses, as COLMAP:
// calibrated, uncalibrated, planar, panoramic, planar or panoramic.
bool IsUsableTwoViewConfig(int config);

// Union-find over the inlier matches of the usable pairs, pairs with the
// most inliers first; a match that would give a track two features of one
// image is refused (a wrong match would join them), so no track has two.
// num_features: features per image id.
Tracks BuildTracks(const std::map<int64_t, size_t>& num_features,
                   const std::vector<Database::VerifiedPair>& pairs);

}  // namespace obsfm
