#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "obsfm/scene/correspondences.h"
#include "obsfm/scene/two_view_geometry.h"

namespace obsfm {

// Union-find over the inlier matches of the usable pairs
// (IsUsableTwoViewConfig), pairs with the most inliers first; a match that
// would give a track two features of one image is refused (a wrong match
// would join them), so no track has two. num_features: features per image
// id.
Tracks BuildTracks(const std::map<int64_t, size_t>& num_features,
                   const std::vector<VerifiedPair>& pairs);

}  // namespace obsfm
