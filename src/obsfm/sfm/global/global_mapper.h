#pragma once

#include <map>
#include <string>
#include <vector>

#include "obsfm/sfm/bundle_adjustment/bundle_adjustment.h"
#include "obsfm/sfm/bundle_adjustment/self_calibration.h"
#include "obsfm/sfm/estimators/pair_poses.h"
#include "obsfm/sfm/estimators/triangulation.h"
#include "obsfm/sfm/global/global_positioning.h"
#include "obsfm/sfm/global/rotation_averaging.h"
#include "obsfm/sfm/global/strained_images.h"
#include "obsfm/sfm/incremental/incremental_mapper.h"

namespace obsfm {

// Global SfM seeded by the flight's priors (beyond the paper; GLOMAP's
// pipeline, which uses no priors): (1) relative poses of the verified
// pairs, the twin closest to the attitude priors where they exist, (2)
// rotation averaging started from the attitude priors, wrong relative
// rotations dropped, (3) global positioning of centres and points with the
// GNSS centres as priors, (4) triangulation of every track, (5) rounds of
// robust bundle adjustment (with the GNSS priors when they seeded it),
// filtering and retriangulation, self-calibrated with the incremental
// mapper's safeguards.
struct GlobalMapperOptions {
  PairPoseOptions relative_pose;  // sfm/estimators/pair_poses.h
  RotationAveragingOptions rotation_averaging;
  GlobalPositioningOptions positioning;
  // Attitude priors (SfmImage::prior_rotation) start the rotation
  // averaging and choose relative-pose twins. Without them the averaged
  // rotations are turned into the GNSS frame by the relative translations.
  // GNSS priors are needed either way: three or more per component.
  bool use_attitude_priors = true;
  // A component's GNSS priors spread less than this many times their
  // sigma give it no scale: not mapped (WhyPriorsFixNoScale, as
  // GeoreferenceOptions::min_spread_sigmas).
  double min_gnss_spread_sigmas = 1.0;
  // Triangulation: the first pass from the positioned cameras accepts rays
  // up to this error (pixels); later passes use `triangulation`.
  double first_triangulation_max_error_px = 12.0;
  TriangulationOptions triangulation;  // 4 px, 1.5 deg
  bool ignore_two_view_tracks = true;  // as the incremental mapper
  // ... but not those of an image with fewer tracks of three or more images
  // than this: in a block of low overlap (under a half along the strips no
  // point is in three images) they are all it has, its position held by
  // its GNSS prior.
  int two_view_tracks_below_multiview = 100;
  double filter_max_error_px = 4.0;
  double filter_min_tri_angle_deg = 1.5;
  // Coarse to fine: the first adjustments on each image's longest this
  // many tracks (0: all), then every track triangulated from the adjusted
  // cameras and adjusted again. The first adjustment from the positioning
  // takes the most iterations, and the long tracks fix the cameras with a
  // fraction of the residuals.
  int coarse_tracks_per_image = 100;
  // Bundle adjustment rounds, self-calibrated from the first (held
  // intrinsics let the first filter strip the image corners, where an
  // unrefined distortion errs most: k1 then settled 10 % off on a nadir
  // block), each followed by filtering and retriangulation, until fewer
  // than 0.1 % of the observations change.
  int ba_rounds = 5;
  int ba_max_iterations = 50;
  // After each full round's filtering and retriangulation, the images left
  // strained (their RMSE well above the median image's: a region off
  // whose disagreeing observations the filter had taken) adjusted again
  // with their neighbours, the rest held, then filtered and retriangulated
  // again (sfm/global/strained_images.h; its adjustment options from `ba`).
  bool adjust_strained_images = true;
  StrainedImagesOptions strained;
  BundleAdjustmentOptions ba;
  SelfCalibrationOptions calibration;
  // An image left with fewer observations than this after the adjustments
  // (a wrong rotation from a weakly connected image: its rays fit nothing)
  // gets its pose from its 2D-3D correspondences (P3P RANSAC as the
  // incremental mapper registers, this error and inliers), and the model
  // one more round of adjustment; one still below it is taken out of the
  // model (reported).
  int min_image_observations = 15;
  double abs_pose_max_error_px = 12.0;
  int abs_pose_min_num_inliers = 30;
  int min_model_size = 3;
  // Further view-graph components as models of their own (else the
  // largest only; the others reported).
  bool multiple_models = true;
  int num_threads = 0;  // 0: all cores
  ProgressCallback progress;

  void Check() const;  // throws std::invalid_argument
};

// What the global steps did (beside MapperSummary's shared fields).
struct GlobalMapperReport {
  size_t pairs = 0, relative_poses = 0;  // pairs in, poses estimated
  size_t relative_poses_from_prior = 0;  // a homography twin by the prior
  // Pairs whose relative rotation disagreed with the averaged rotations
  // (image names, residual degrees), or, a bridge, with the attitude
  // priors beyond it (the angle between its sides' turns).
  struct DroppedPair {
    std::string image1, image2;
    double residual_deg = 0;
    bool bridge = false;
  };
  std::vector<DroppedPair> dropped_pairs;
  // Dropped pairs whose pose, estimated again towards the averaged
  // rotations, agreed with them (kept in the second averaging).
  size_t pairs_readmitted = 0;
  size_t components = 0;  // of the view graph after dropping
  // With attitude priors all components are one model; images with no
  // kept relative rotation start from their prior.
  size_t images_from_prior = 0;
  bool rotations_from_priors = false;
  // Attitude priors at odds with the relative rotations, not used (image
  // name, angle to the rotation the relative rotations give, degrees).
  std::vector<std::pair<std::string, double>> rejected_attitude_priors;
  // Without attitude priors, the averaged rotations turned into the GNSS
  // frame by the relative translation directions (pairs used, their RMS
  // angle to the GNSS baselines, degrees).
  size_t frame_pairs = 0;
  double frame_rms_deg = 0;
  int rotation_averaging_rounds = 0;
  double rotation_rms_residual_deg = 0;  // of the kept relative rotations
  // Their sigma at the reference weight the averaging used (the option's
  // floor or the block's own estimate; RotationAveragingResult).
  double relative_rotation_sigma_deg = 0;
  GlobalPositioningSummary positioning;  // of the largest model
  size_t ba_rounds = 0;
  size_t images_reregistered = 0;  // by their 2D-3D correspondences
  // Images adjusted again as strained (above the RMSE ratio; counted once
  // a refinement) and the neighbours adjusted with them.
  size_t images_strained = 0, strained_neighbours = 0;
  double relative_pose_s = 0, rotation_averaging_s = 0, positioning_s = 0,
         triangulation_s = 0, ba_s = 0;
};

// Models, largest first, in the GNSS frame (no similarity needed);
// `summary` as the incremental mapper fills it (models, unregistered with
// the reason, calibration, global BA times).
std::vector<Reconstruction> RunGlobalMapper(const MapperInput& input,
                                            const GlobalMapperOptions& options,
                                            MapperSummary* summary,
                                            GlobalMapperReport* report);

}  // namespace obsfm
