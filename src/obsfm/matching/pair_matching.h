#pragma once

// Matching and verifying pairs of images, wherever it runs (the match
// stage's threads or a cluster worker): no database.

#include <functional>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "obsfm/geometry/camera_model.h"
#include "obsfm/matching/matcher.h"
#include "obsfm/matching/two_view.h"
#include "obsfm/scene/camera_pose.h"
#include "obsfm/scene/features.h"
#include "obsfm/scene/two_view_geometry.h"

namespace obsfm {

// What matching and verifying a pair needs of one image.
struct ImageFeatures {
  FeatureKeypoints keypoints;
  FeatureDescriptors descriptors;
  CameraIntrinsics camera;
  bool calibrated = false;
  std::optional<CameraPose> prior;
  std::vector<Eigen::Vector2d> normalized;  // undistorted, with a prior
};

// The features with their camera (the database row's intrinsics, focal
// known when the row says so) and prior pose.
std::shared_ptr<const ImageFeatures> MakeImageFeatures(
    FeatureKeypoints keypoints, FeatureDescriptors descriptors,
    const CameraIntrinsics& camera, bool calibrated,
    const std::optional<CameraPose>& prior);

// How a pair is verified and whether its candidates are held to the
// epipolar band of the prior poses.
struct PairMatchingOptions {
  VerificationOptions verification;
  // Beyond the paper: restrict candidates to the epipolar band of the prior
  // poses (database prior_q/prior_t); pairs without priors, or with camera
  // centres closer than 1 cm, are matched unguided. Off by default: attitude
  // priors can be wrong (see the Brighton Beach images rotated by 180 deg).
  bool guided_by_priors = false;
  double guided_max_angle_deg = 3.0;  // half-width of the band

  void Check() const;  // throws std::invalid_argument
};

struct PairResult {
  int64_t id1 = -1, id2 = -1;
  FeatureMatches matches;
  TwoViewGeometry geometry;
};

struct MatchedPair {
  PairResult result;
  bool guided = false;
  // The pair's share of its batch's matching, plus its verification.
  double seconds = 0;
  // Its parts, and its share of the batch's feature reading.
  double match_seconds = 0, verify_seconds = 0, read_seconds = 0;
};

using FeatureSource =
    std::function<std::shared_ptr<const ImageFeatures>(int64_t image_id)>;

// Matching of a batch of pairs (one FeatureMatcher::MatchBatch call), then
// verification of each on this thread: what the match stage does with a
// pair, wherever it runs.
std::vector<MatchedPair> MatchAndVerify(
    const FeatureMatcher& matcher, const FeatureSource& features,
    const PairMatchingOptions& options,
    const std::vector<std::pair<int64_t, int64_t>>& pairs);

}  // namespace obsfm
