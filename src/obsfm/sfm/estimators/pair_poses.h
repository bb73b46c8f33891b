#pragma once

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <vector>

#include "obsfm/scene/reconstruction.h"
#include "obsfm/scene/two_view_geometry.h"

namespace obsfm {

// Relative poses of verified pairs for the global mapper.
struct PairPoseOptions {
  // RANSAC inlier distance (pixels, over the focal length for the
  // normalised one) and the inliers a pose needs.
  double max_error_px = 4.0;
  int min_inliers = 30;
  // Twins: a homography decomposition that, refined, differs from the
  // essential matrix's refined pose by this many degrees or more, explains
  // 95 % of its inliers and lies closer to the attitude priors' relative
  // rotation replaces it (over nearly planar ground the two fit about as
  // well, RANSAC can take the wrong one for obliques along a strip, and
  // chains of such pairs would turn whole runs of images).
  double twin_min_deg = 2.0;
  // ... looked for only when the essential matrix's pose lies this far
  // from the priors' relative rotation (a homography RANSAC and the
  // refinements on every pair made the relative poses 16.5 of the 90-image
  // dense block's 19.2 s; with the check 9.3 s, the same poses after the
  // averaging).
  double twin_check_deg = 6.0;

  void Check() const;  // throws std::invalid_argument
};

struct PairPose {
  size_t pair = 0;  // index into the caller's pairs
  Rigid3d cam2_from_cam1;
  size_t inliers = 0;
  bool from_prior = false;  // a twin chosen by the attitude priors
};

// The relative pose of one verified pair from its inlier matches: the
// essential matrix's (OpenCV's USAC on at most 400 correspondences, then
// refined on the Sampson distances of all), or where both images have an
// attitude prior and use_priors a twin closer to the prior relative
// rotation (see PairPoseOptions). With a `target` (the averaged rotations'
// cam2_from_cam1, for a pair the averaging dropped): the twin closest to
// it, none unless the refined pose lies within `target_max_deg` of it.
// Deterministic: OpenCV's generator is seeded by the pair.
std::optional<PairPose> EstimatePairPose(
    const Reconstruction& scene, const VerifiedPair& pair,
    const PairPoseOptions& options, bool use_priors,
    const Eigen::Quaterniond* target = nullptr, double target_max_deg = 0);

// Without attitude priors the averaged rotations are in a frame of their
// own; with GNSS centres the relative translation directions turn them into
// the GNSS frame: for a pair, c2 - c1 points along -R2^T t21 in the
// rotations' frame and along the GNSS baseline in the world. The rotation
// between the two sets of directions (Kabsch, baselines of at least 5 GNSS
// sigmas, refitted without those more than 20 degrees off) is applied to
// the rotations. False when fewer than 10 pairs allow it; `used` and
// `rms_deg`: the pairs kept and their RMS angle.
bool AlignRotationsToGnss(const Reconstruction& scene,
                          const std::vector<const PairPose*>& pairs,
                          const std::vector<VerifiedPair>& verified,
                          std::map<int64_t, Eigen::Quaterniond>* rotations,
                          size_t* used, double* rms_deg);

}  // namespace obsfm
