#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

namespace obsfm {

// One observation: feature point2D_idx of image image_id.
struct TrackElement {
  int64_t image_id = -1;
  uint32_t point2D_idx = 0;
  bool operator==(const TrackElement& o) const {
    return image_id == o.image_id && point2D_idx == o.point2D_idx;
  }
};

// Feature tracks: the connected sets of verified matches across images,
// what the mapper reads (sfm/tracks.h builds them).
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

}  // namespace obsfm
