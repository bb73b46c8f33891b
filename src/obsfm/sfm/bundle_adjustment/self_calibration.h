#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "obsfm/scene/reconstruction.h"
#include "obsfm/sfm/bundle_adjustment/bundle_adjustment.h"

namespace obsfm {

// Self-calibration that stays physical. A bundle adjustment that refines
// intrinsics refines only the cameras the block constrains (enough
// registered images and observations, as COLMAP waits before refining
// extra parameters; the focal length only from views in more than one
// direction, see min_focal_view_spread_deg); afterwards each refined
// camera is checked:
//  - the radial distortion must stay monotonic from the principal point to
//    the image corner (a lens cannot fold the image back on itself) and the
//    principal point inside the image;
//  - the focal length must stay within max_focal_change of its prior (rig
//    file, EXIF).
// A camera that fails is reset to its prior (the focal length only when the
// prior has no distortion) and held, and the adjustment is redone from the
// state before it. When only the focal bound failed and holding it costs
// more than held_rmse_tolerance of the reprojection RMSE, the data disagree
// with the prior: the refined result is kept and the disagreement reported.
struct SelfCalibrationOptions {
  double max_focal_change = 0.1;  // relative to the prior
  double held_rmse_tolerance = 0.05;
  // The data may move a focal length past max_focal_change when holding it
  // costs more than held_rmse_tolerance of the RMSE (the prior is wrong),
  // but never past this: beyond it the camera is held where it was (a block
  // going wrong drags its intrinsics along, and the RMSE test passes then).
  double max_focal_change_rejected = 0.3;
  // Refine a camera's intrinsics only with this many registered images and
  // observations.
  int min_images = 5;
  int min_observations = 500;
  // ... and its focal length only once the optical axes of the model's
  // registered images spread this far (the largest angle from their mean
  // direction), unless position priors fix the scale. Views that differ by
  // translations and turns about a common axis leave the focal length
  // unobservable (a critical motion: the model stretched along the axis
  // fits as well), so a model grown along one strip of one oblique camera
  // would let it absorb whatever the distortion model misses; its
  // distortion is refined meanwhile.
  double min_focal_view_spread_deg = 5.0;

  void Check() const;  // throws std::invalid_argument
};

// What happened to one camera's self-calibration (kept across adjustments:
// a held camera stays held).
struct CameraCalibrationState {
  enum class Status {
    kNotRefined,  // constrained too weakly so far (or refinement is off)
    kRefined,
    kHeld,           // reset to the prior and held (all intrinsics)
    kFocalHeld,      // focal length held at the prior, distortion refined
    kPriorRejected,  // the data moved the focal beyond the bound
  };
  Status status = Status::kNotRefined;
  std::string reason;  // why held or rejected
  // What the data wanted when the camera was last held or its prior
  // rejected: the refined focal length, and the adjustment's RMSE with the
  // camera refined and held (0: never so).
  double wanted_focal_px = 0;
  double rmse_refined_px = 0, rmse_held_px = 0;
};

struct SelfCalibrationState {
  std::map<int64_t, CameraCalibrationState> cameras;
  std::vector<std::string> events;  // one line per hold or rejection
};

const char* CalibrationStatusName(CameraCalibrationState::Status status);

// Empty when the intrinsics are physical (finite positive focal length,
// principal point in the image, monotonic radial distortion), else why not.
std::string UnphysicalIntrinsics(const CameraIntrinsics& intrinsics);
// Empty when the focal length lies within max_focal_change of a known prior
// (or none is known), else by how much it does not.
std::string FocalOutOfBound(const SfmCamera& camera, double max_focal_change);
// The first of the two that fails (the focal bound only when check_focal).
std::string ImplausibleIntrinsics(const SfmCamera& camera,
                                  double max_focal_change, bool check_focal);

// True when r (1 + k1 r^2 + k2 r^4 + k3 r^6) increases from the principal
// point out to the farthest image corner.
bool RadialDistortionIsMonotonic(const CameraIntrinsics& intrinsics);

// BundleAdjust with the checks above when config.refine_intrinsics.
BundleAdjustmentSummary BundleAdjustWithSelfCalibration(
    const SelfCalibrationOptions& calibration,
    const BundleAdjustmentOptions& options, BundleAdjustmentConfig config,
    Reconstruction* reconstruction, SelfCalibrationState* state);

}  // namespace obsfm
