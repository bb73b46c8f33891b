#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include "obsfm/scene/reconstruction.h"
#include "obsfm/sfm/bundle_adjustment/bundle_adjustment.h"
#include "obsfm/sfm/bundle_adjustment/self_calibration.h"
#include "obsfm/sfm/estimators/triangulation.h"
#include "obsfm/sfm/georeferencing/prior_frame.h"
#include "obsfm/sfm/tracks.h"
#include "obsfm/util/progress.h"

namespace obsfm {

// Incremental SfM (paper Section 4; COLMAP's defaults where they apply).
struct IncrementalMapperOptions {
  // Initial pair: enough track-consistent inliers of E and a wide enough
  // median triangulation angle, relaxed by half twice when none passes.
  int init_min_num_inliers = 100;
  double init_min_tri_angle_deg = 16.0;
  int init_max_pairs_tried = 30;  // per angle level
  // Registration (P3P inside RANSAC, OpenCV, then Levenberg-Marquardt).
  double abs_pose_max_error_px = 12.0;
  int abs_pose_min_num_inliers = 30;
  double abs_pose_min_inlier_ratio = 0.25;
  // Registration the priors support: an image with a GNSS prior whose pose
  // has fewer inliers than the above, but at least these, is accepted when
  // that pose, through the model's tie to the priors of the images already
  // registered (prior_frame), lands within prior_frame.max_center_sigmas of
  // its GNSS prior and prior_frame.max_rotation_deg of its attitude prior.
  // An image RANSAC finds no pose for starts from the pose its priors give
  // (both needed). 0: off.
  int prior_pose_min_num_inliers = 12;
  double prior_pose_min_inlier_ratio = 0.1;
  PriorFrameOptions prior_frame;
  // Triangulation and filtering.
  TriangulationOptions triangulation;  // 4 px, 1.5 deg
  // COLMAP's default: after the initial pair, tracks of two images get no
  // point. Such a point can never help register a third image and has no
  // redundancy to expose a wrong match; it only makes every adjustment
  // bigger.
  bool ignore_two_view_tracks = true;
  double filter_max_error_px = 4.0;
  double filter_min_tri_angle_deg = 1.5;
  // Local BA after every N registrations over the new image and its most
  // connected registered neighbours (0: none).
  int local_ba_every = 1;
  int local_ba_num_images = 6;
  int local_ba_max_iterations = 25;  // COLMAP's
  // Observations of a local BA's points from images outside it, at most
  // per point (BundleAdjustmentConfig::max_constant_observations_per_point).
  int local_ba_max_fixed_observations = 12;
  // A local BA's points not seen by the new image and fixed by this many
  // images outside it are held (BundleAdjustmentConfig::
  // hold_points_min_constant_observations; 0: all refined, as COLMAP).
  // Measured on a 165-image oblique block: 40 % fewer residuals and local
  // BA time, the same final poses.
  int local_ba_hold_points_min_fixed = 3;
  int global_ba_max_iterations = 50;
  // Global BA (intrinsics refined) whenever the model has grown by this
  // factor since the last one, and at the end.
  double global_ba_growth = 1.25;
  int global_ba_max_refinements = 3;
  // A model with fewer images is dropped; when the block splits, further
  // models start from the images left (several components).
  int min_model_size = 3;
  bool multiple_models = true;
  BundleAdjustmentOptions ba;
  // Which cameras the global adjustments refine, and the checks that keep
  // their intrinsics physical.
  SelfCalibrationOptions calibration;
  // (images registered in all models so far, images in the input).
  ProgressCallback progress;

  void Check() const;  // throws std::invalid_argument
};

struct MapperInput {
  Reconstruction scene;  // cameras and images (2D points, priors), no poses
  Tracks tracks;
  std::vector<VerifiedPair> pairs;  // usable configs only
};

// Which rule put an image in a model.
struct ImageRegistration {
  // "initial pair"; "2D-3D" (enough inliers on their own); "priors" (fewer,
  // with a pose that agrees with the image's priors); the global mapper's
  // "view graph" (averaged rotation, positioned, kept by the adjustments).
  std::string rule;
  // The inliers and correspondences of the registration (the global mapper:
  // the image's observations in the model, no correspondences).
  size_t inliers = 0, correspondences = 0;
  // Rule "priors": how the accepted pose agreed with them.
  PriorAgreement agreement;
};

struct MapperSummary {
  size_t models = 0;
  // Per image in a model (by name), the rule that accepted it.
  std::map<std::string, ImageRegistration> registration;
  // Images in no model and why (no verified pair, too few 2D-3D
  // correspondences, pose estimation failed).
  std::map<std::string, std::string> unregistered;
  std::vector<std::string> log;  // one line per stage event
  size_t local_ba_runs = 0, global_ba_runs = 0;
  // Self-calibration per camera (held, refined against the prior, ...);
  // the final adjustments after mapping go on from it.
  SelfCalibrationState calibration;
  // Where the time went (seconds).
  double init_s = 0, registration_s = 0, triangulation_s = 0, local_ba_s = 0,
         global_ba_s = 0;
  BundleAdjustmentTimes local_ba_times, global_ba_times;  // inside Ceres
  double time_s = 0;
};

// Models, largest first.
std::vector<Reconstruction> RunIncrementalMapper(
    const MapperInput& input, const IncrementalMapperOptions& options,
    MapperSummary* summary);

}  // namespace obsfm
