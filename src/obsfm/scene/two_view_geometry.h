#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>

#include "obsfm/scene/features.h"

namespace obsfm {

// COLMAP's two-view geometry configurations (the values of its database's
// `config` column).
enum class TwoViewConfig : int {
  kUndefined = 0,
  kDegenerate = 1,
  kCalibrated = 2,
  kUncalibrated = 3,
  kPlanar = 4,
  kPanoramic = 5,
  kPlanarOrPanoramic = 6,
  kWatermark = 7,
  kMultiple = 8,
};

// COLMAP's largest image id + 1; ids outside [0, kMaxImageId) throw
// std::invalid_argument in CheckImageId.
constexpr int64_t kMaxImageId = 2147483647;
void CheckImageId(int64_t image_id);

// COLMAP's pair id of two images: id1 * 2147483647 + id2 with id1 < id2.
uint64_t ImagePairId(int64_t image_id1, int64_t image_id2);
std::pair<int64_t, int64_t> ImagesOfPairId(uint64_t pair_id);

// The configuration of a stored code; kUndefined for a code COLMAP 3.8 does
// not have.
TwoViewConfig TwoViewConfigFromCode(int64_t code);
// "CALIBRATED", ... as COLMAP names them.
std::string TwoViewConfigName(TwoViewConfig config);

// The configurations whose inliers relate the two views, as COLMAP's mapper
// uses them: calibrated, uncalibrated, planar, panoramic, planar or
// panoramic; never undefined, degenerate, watermark or multiple.
bool IsUsableTwoViewConfig(TwoViewConfig config);

struct TwoViewGeometry {
  TwoViewConfig config = TwoViewConfig::kUndefined;
  FeatureMatches inlier_matches;
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  Eigen::Vector4d qvec = Eigen::Vector4d(1, 0, 0, 0);  // cam2_from_cam1
  Eigen::Vector3d tvec = Eigen::Vector3d::Zero();
};

// A verified image pair as the tracks and the mapper read it: the images
// (id1 < id2), its configuration and inlier matches (no matrices).
struct VerifiedPair {
  int64_t image_id1 = -1, image_id2 = -1;
  TwoViewConfig config = TwoViewConfig::kUndefined;
  FeatureMatches inlier_matches;
};

}  // namespace obsfm
