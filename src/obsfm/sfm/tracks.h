#pragma once

#include <Eigen/Core>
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

// SIFT gives a keypoint one feature per dominant orientation (VLFeat and
// COLMAP: about a fifth of the features), and each is matched on its own:
// without this one 3D point becomes parallel tracks, triangulated twice
// and counted twice in every adjustment. Features at the same position of
// one image are one observation: each pair's inlier matches are remapped to
// the first feature at each position and repeated matches dropped. Returns
// how many matches were dropped.
size_t MergeColocatedFeatures(
    const std::map<int64_t, const std::vector<Eigen::Vector2d>*>& points2D,
    std::vector<VerifiedPair>* pairs);

// The tracks of one block as the mapper sees them: colocated features
// merged (which rewrites `pairs`), then BuildTracks over the usable pairs,
// each image with as many features as it has positions in `points2D`.
Tracks BuildObservationTracks(
    const std::map<int64_t, const std::vector<Eigen::Vector2d>*>& points2D,
    std::vector<VerifiedPair>* pairs);

}  // namespace obsfm
