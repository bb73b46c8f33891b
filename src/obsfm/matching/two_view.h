#pragma once

#include "obsfm/geometry/camera_model.h"
#include "obsfm/scene/features.h"
#include "obsfm/scene/two_view_geometry.h"

namespace obsfm {

// Geometric verification with COLMAP 3.8's defaults (TwoViewGeometryOptions
// and SiftMatchingOptions).
struct VerificationOptions {
  double max_error = 4.0;  // pixels
  double confidence = 0.999;
  int max_num_trials = 10000;
  int min_num_inliers = 15;
  double min_inlier_ratio = 0.25;
  // A homography explaining more than this share of the inliers of the
  // epipolar model makes the pair planar (or panoramic).
  double max_h_inlier_ratio = 0.8;
  // E is taken (calibrated) when its inliers are more than this share of
  // F's; else the calibration is doubted and F is used.
  double min_e_f_inlier_ratio = 0.95;
  // Watermark test: inliers in the border frame (this share of the image
  // diagonal) of both images, explained by one translation for this share of
  // all inliers, make the pair a WATERMARK.
  bool detect_watermark = true;
  double watermark_border_size = 0.1;
  double watermark_min_inlier_ratio = 0.7;
  // Beyond COLMAP: the translation of a watermark is at most this share of
  // the image diagonal (a mark stays in place; strip neighbours move).
  double watermark_max_shift = 0.02;

  void Check() const;  // throws std::invalid_argument
};

// RANSAC (OpenCV's USAC) estimates of F, of E when both cameras have known
// focal lengths (on undistorted normalised points), and of H, chosen as
// COLMAP 3.8 chooses: CALIBRATED when E explains nearly what F does (with the
// relative pose cam2_from_cam1 from E), UNCALIBRATED with F,
// PLANAR_OR_PANORAMIC when H explains most of those inliers (or alone),
// WATERMARK when one image translation explains them in the border frames,
// DEGENERATE below min_num_inliers (or min_inlier_ratio of the matches).
// Inliers of the model with the most are the verified matches.
TwoViewGeometry EstimateTwoViewGeometry(
    const CameraIntrinsics& camera1, bool calibrated1,
    const FeatureKeypoints& keypoints1, const CameraIntrinsics& camera2,
    bool calibrated2, const FeatureKeypoints& keypoints2,
    const FeatureMatches& matches, const VerificationOptions& options);

}  // namespace obsfm
