#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <vector>

namespace obsfm {

// One relative rotation of the view graph: cam2_from_cam1 of images
// (id1, id2), with a weight (its inlier count).
struct RelativeRotation {
  int64_t image_id1 = -1, image_id2 = -1;
  Eigen::Quaterniond cam2_from_cam1 = Eigen::Quaterniond::Identity();
  double weight = 1;
};

// Robust rotation averaging (beyond the paper; GLOMAP's first step), seeded
// by the images' attitude priors (IMU and rig mounts) where they have them.
struct RotationAveragingOptions {
  // Angular standard deviation of a relative rotation of `reference_weight`
  // inliers; one of w inliers has sigma * sqrt(reference_weight / w).
  double relative_sigma_deg = 0.1;
  double reference_weight = 100;
  // When the block's own relative rotations say they are noisier than
  // relative_sigma_deg (a floor), that noise is used: estimated after the
  // first round from their residuals scaled to reference_weight (median
  // angle, 1.538 sigma, over the root of the share of the residual the
  // view graph's cycles leave) and the averaging redone. Inlier counts
  // overstate the accuracy of a relative rotation from a narrow field of
  // view over nearly planar ground, and weighted by them the relative
  // rotations would overrule the priors. A bias every pair shares (a strip bent
  // by uncalibrated intrinsics) closes every cycle and is not seen.
  bool estimate_relative_sigma = true;
  // Cauchy loss on the relative residuals, in sigmas: a wrong relative
  // rotation (a twin of the essential matrix, a repeated facade) weighs
  // like a few sigmas, not like its square.
  double loss_scale = 3.0;
  // Attitude priors (cam_from_world), when given: this standard deviation
  // each axis (consumer IMUs with gimbal or mount: a few degrees), Huber
  // loss at prior_loss_scale sigmas. With priors the rotations are in the
  // priors' frame; without, one image is held at its initial value.
  double prior_sigma_deg = 3.0;
  double prior_loss_scale = 3.0;
  // A prior further than this from the rotations the relative rotations
  // alone give (averaged first without priors, then turned onto the
  // priors by the consensus of each component) is wrong, not noisy: not
  // used (and listed). On the Brighton block the gimbal yaw of one strip
  // is 180 deg off the images'; as priors they made every relative
  // rotation between the strips an outlier. 0: every prior used.
  double max_prior_error_deg = 20.0;
  // Relative rotations further than this from the averaged ones are
  // dropped and the averaging repeated, at most max_rounds times.
  double max_relative_error_deg = 5.0;
  // A relative rotation that alone joins two parts of the view graph (a
  // bridge) no cycle confirms; only the priors can. With priors it is
  // dropped (and the averaging repeated) when the mean turn from the
  // priors to the averaged rotations differs between its two sides by
  // more than max_bridge_sigmas standard errors (the prior noise, as the
  // block's priors show it, over the root of each side's images; sides of
  // two images or more) and min_bridge_deg: a side is then placed by its
  // own priors, its tracks join it in the adjustments. On the 5000-image
  // synthetic block two such relative rotations, about 4 deg off over
  // nearly planar ground, turned the chains of backward obliques beyond
  // them: 8 images ended 5 to 30 m from the truth. 0: no bridge dropped.
  double max_bridge_sigmas = 3.0;
  double min_bridge_deg = 1.0;
  int max_rounds = 7;
  int max_num_iterations = 100;
  int num_threads = 0;  // 0: all cores

  void Check() const;  // throws std::invalid_argument
};

struct RotationAveragingResult {
  // cam_from_world of every image reached by a kept relative rotation (and
  // of images with a prior but no kept edge: none; they are not placed).
  std::map<int64_t, Eigen::Quaterniond> rotations;
  // Indices into the input of the relative rotations dropped as outliers,
  // with their residual angle (degrees) at the time (a bridge's: the angle
  // between its sides' turns).
  std::vector<std::pair<size_t, double>> dropped;
  std::set<size_t> dropped_bridges;  // of those, bridges (max_bridge_sigmas)
  // Residual angle of every input relative rotation in the final solution
  // (degrees; NaN for one whose images were not placed).
  std::vector<double> residual_deg;
  // Images whose prior was not used (max_prior_error_deg), with its angle
  // to the rotation the relative rotations give (degrees).
  std::vector<std::pair<int64_t, double>> rejected_priors;
  int rounds = 0;
  // The relative rotations' sigma at reference_weight the final round used
  // (relative_sigma_deg or the block's estimate), and that estimate (0:
  // too few cycles to tell, or not estimated).
  double relative_sigma_deg = 0;
  double estimated_relative_sigma_deg = 0;
  double time_s = 0;
  bool used_priors = false;
};

// The angle of a rotation, degrees.
double RotationAngleDeg(const Eigen::Quaterniond& q);

// Averages the relative rotations of one connected view graph. Images
// without a prior start from a maximum spanning tree of the relative
// rotations (strongest first) grown from those with one (or from the image
// with the largest weight when none has one). Priors not given for every
// image are used where given; those at odds with the relative rotations
// are not (max_prior_error_deg).
RotationAveragingResult AverageRotations(
    const std::vector<RelativeRotation>& relative,
    const std::map<int64_t, Eigen::Quaterniond>& priors,
    const RotationAveragingOptions& options);

}  // namespace obsfm
