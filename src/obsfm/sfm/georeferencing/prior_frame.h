#pragma once

#include <string>

#include "obsfm/scene/reconstruction.h"

namespace obsfm {

// A model in the making tied to its images' priors: the similarity from the
// model's frame to the priors' (local ENU) frame that the registered images
// with priors agree on, so that an image about to be registered can be
// checked against its own GNSS and attitude priors.
//
// With attitude priors the rotation is the robust mean of each image's
// prior^-1 * cam_from_model, and the scale and shift come from the centres
// (a median over pairs, then least squares on the centres within
// max_center_sigmas): centres on one line (a strip) then fix it too.
// Without them the centres alone must fix all seven (Umeyama), which
// needs them off one line.
struct PriorFrameOptions {
  // Registered images with a GNSS prior needed (two more without attitude).
  int min_images = 3;
  // Centres whose spread about their centroid is under this many prior
  // sigmas fix no scale.
  double min_spread_sigmas = 2.0;
  // Without attitude priors: centres across their line under this many
  // sigmas fix no turn about it.
  double min_cross_spread_sigmas = 3.0;
  // A registered image whose centre is further than this many times the
  // norm of its prior's sigmas from its prior, or whose rotation is further
  // than max_rotation_deg from its attitude prior, is left out of the tie
  // (a wrong prior, or a wrong pose).
  double max_center_sigmas = 3.0;
  double max_rotation_deg = 10.0;

  void Check() const;  // throws std::invalid_argument
};

struct PriorFrame {
  bool ok = false;
  Sim3d priors_from_model;
  bool from_attitude = false;   // the rotation from the attitude priors
  size_t images = 0;            // registered with a GNSS prior
  size_t inliers = 0;           // of those, the ones the tie fits
  double center_rmse_m = 0;     // of the inliers, priors' frame
  double rotation_rms_deg = 0;  // of the inliers (from_attitude)
  std::string failure;          // why not ok
};

PriorFrame TiePriorFrame(const PriorFrameOptions& options,
                         const Reconstruction& reconstruction);

// How a pose (cam_from_model) of `image` agrees with its priors through the
// tie: the centre's distance from its GNSS prior (metres, priors' frame)
// and in sigmas (over the norm of the prior's sigmas and the tie's RMSE
// together), and the rotation's angle to the attitude prior (degrees; -1:
// the image has none).
struct PriorAgreement {
  double center_error_m = 0, center_sigmas = 0;
  double rotation_error_deg = -1;
};
PriorAgreement AgreementWithPriors(const PriorFrame& frame,
                                   const SfmImage& image,
                                   const Rigid3d& cam_from_model);

// The pose (cam_from_model) that the image's GNSS and attitude priors give
// through the tie; the image must have both.
Rigid3d PoseFromPriors(const PriorFrame& frame, const SfmImage& image);

}  // namespace obsfm
