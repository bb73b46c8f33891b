#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "obsfm/scene/reconstruction.h"
#include "obsfm/sfm/bundle_adjustment/bundle_adjustment.h"
#include "obsfm/sfm/bundle_adjustment/self_calibration.h"

namespace obsfm {

// A ground control or check point in the model's frame (local ENU).
struct GroundControlPoint {
  std::string name;
  bool check = false;  // check points only measure; control points constrain
  Eigen::Vector3d known = Eigen::Vector3d::Zero();
  std::vector<std::pair<int64_t, Eigen::Vector2d>> observations;  // image, px
  int line = 0;  // first line in the GCP file
};

struct GroundControlOptions {
  // Survey standard deviations of the control points (metres).
  double sigma_xy_m = 0.02;
  double sigma_z_m = 0.03;
  BundleAdjustmentOptions ba;
  SelfCalibrationOptions calibration;

  void Check() const;  // throws std::invalid_argument
};

struct GcpResidual {
  std::string name;
  bool check = false;
  int observations = 0;   // in oriented images
  bool measured = false;  // triangulated from >= 2 oriented images
  Eigen::Vector3d residual = Eigen::Vector3d::Zero();  // images - survey
  Eigen::Vector3d known = Eigen::Vector3d::Zero();     // survey, model frame
};

// With the GNSS priors in the adjustment: the most the cameras may spread
// from their GNSS positions after it (RMS in units of the priors' sigmas, a
// common shift allowed; or twice the spread before it) before it is rolled
// back.
inline constexpr double kMaxGnssSpreadSigmas = 5.0;

struct GroundControlReport {
  bool adjusted = false;
  // The adjustment with GNSS priors left the cameras far from them: undone.
  bool rolled_back = false;
  // SpreadFromPriors before and after the adjustment (0: no GNSS in it).
  std::pair<double, double> gnss_spread_sigmas = {0, 0};
  size_t control_used = 0, check_used = 0;
  Eigen::Vector3d control_rmse_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d check_rmse_m = Eigen::Vector3d::Zero();
  std::vector<GcpResidual> residuals;
  BundleAdjustmentSummary ba;
  std::vector<std::string> warnings;
};

// Triangulates a GCP from its observations in the oriented images (DLT on
// undistorted rays); empty with fewer than two.
std::optional<Eigen::Vector3d> TriangulateGcp(const Reconstruction& rec,
                                              const GroundControlPoint& gcp);

// The paper's absolute BA (Section 5.5.3): when the model is not yet in the
// GCP frame, first the similarity from three or more triangulated control
// points; then BA with the control points' observations and survey as
// constraints (GNSS priors too when `use_position_priors`). Afterwards every
// point is triangulated again from the refined cameras and compared with its
// survey: RMSE in X/Y/Z for control and check points (the paper's Table 5).
// With the GNSS priors in the adjustment (`options.ba.use_position_priors`)
// an adjustment that leaves the cameras more than kMaxGnssSpreadSigmas from
// them is rolled back with a warning (`rolled_back`).
// Self-calibration goes on from `calibration` (the mapper's; null: afresh).
GroundControlReport AdjustWithGroundControl(
    const GroundControlOptions& options, bool model_in_gcp_frame,
    const std::vector<GroundControlPoint>& gcps, Reconstruction* rec,
    SelfCalibrationState* calibration = nullptr);

}  // namespace obsfm
