#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "obsfm/io/database.h"
#include "obsfm/pipeline/match_stage.h"
#include "obsfm/priors/camera_pose.h"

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

// The prior pose of a database image row (none without both prior_q and
// prior_t).
std::optional<CameraPose> PriorPoseOf(const DbImage& image);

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
    const MatchStageOptions& options,
    const std::vector<std::pair<int64_t, int64_t>>& pairs);

}  // namespace obsfm
