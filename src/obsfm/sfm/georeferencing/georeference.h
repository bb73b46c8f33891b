#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "obsfm/scene/reconstruction.h"

namespace obsfm {

// Least-squares similarity dst ~ sim * src (Umeyama); needs >= 3 points not
// on one line.
Sim3d EstimateSim3(const std::vector<Eigen::Vector3d>& src,
                   const std::vector<Eigen::Vector3d>& dst);

// How points spread about their centroid: the RMS distance along each
// principal axis, largest first (the roots of the scatter's eigenvalues),
// and the axis of the largest (unit).
struct PointSpread {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d rms = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
};
PointSpread SpreadOf(const std::vector<Eigen::Vector3d>& points);

// The GNSS priors of the images that have one: how they spread, their
// median distance from their (coordinate-wise) median (robust to a few
// wrong ones, and to one at 1e200 m whose square overflows the scatter),
// and their sigma (RMS over the axes and the images).
struct PriorSpread {
  size_t images = 0;
  PointSpread spread;
  double median_distance_m = 0;
  double sigma_m = 0;
};
PriorSpread PriorSpreadOf(const std::vector<const SfmImage*>& images);

// Why the GNSS priors of `images` fix no scale: fewer than three, or their
// median distance from their median under `min_spread_sigmas` times their
// sigma; empty when they do.
std::string WhyPriorsFixNoScale(const std::vector<const SfmImage*>& images,
                                double min_spread_sigmas);

// The angle (radians) of the turn about `axis` (unit, target frame) that,
// applied after `target_from_model`, brings the cameras' rotations
// (cam_from_model) closest to those known in the target frame
// (cam_from_target): the median of each camera's best angle, so that a
// few wrong attitudes do not count. Centres on a line fix a similarity
// but for this turn.
double TwistTowardsRotations(
    const Eigen::Quaterniond& target_from_model, const Eigen::Vector3d& axis,
    const std::vector<Eigen::Quaterniond>& cam_from_model,
    const std::vector<Eigen::Quaterniond>& cam_from_target);

// The turn by `angle` (radians) about the line along `axis` (unit)
// through `pivot`.
Sim3d TurnAboutLine(const Eigen::Vector3d& axis, double angle,
                    const Eigen::Vector3d& pivot);

struct GeoreferenceOptions {
  // Inlier distance of a camera centre to its prior; 0: 3 x the norm of the
  // prior's standard deviations.
  double max_error_m = 0.0;
  // GNSS priors whose median distance from their median is under this
  // many times their sigma (RMS over the axes) fix no scale: not fitted (a
  // receiver without a fix writes one position into every image, and the
  // similarity shrank the model to a point).
  double min_spread_sigmas = 1.0;
  // Across their line they spread under this many sigmas (a corridor, one
  // strip: the rig's cameras share a position): they fix no turn about
  // it (on a synthetic 150-image strip the fitted model ended 73 deg
  // turned). That turn is then set by the attitude priors (three or more,
  // their median), else so that the cameras look down on average (-z).
  double min_cross_spread_sigmas = 3.0;
  int ransac_trials = 500;
  int min_inliers = 3;
  unsigned seed = 0;

  void Check() const;  // throws std::invalid_argument
};

struct GeoreferenceResult {
  bool ok = false;
  Sim3d world_from_model;
  size_t images_with_priors = 0, inliers = 0;
  double rmse_m = 0;  // of the inliers' centres to their priors
  // The registered images whose centre ends beyond the inlier bound from
  // its prior (name, metres), furthest first: a wrong GNSS position, or a
  // part of the block the mapper placed wrongly (a weakly tied chain).
  std::vector<std::pair<std::string, double>> outliers;
  // Why not ok (the priors' spread) when there were priors enough.
  std::string failure;
  // GNSS priors on a line: the turn about it (degrees) and what set it
  // ("attitude priors" or "cameras looking down"; empty: not a line).
  std::string roll_from;
  double roll_deg = 0;
};

// The fit of a model already in the priors' frame (the global mapper's) to
// its GNSS priors, reported as GeoreferenceToPriors reports it (identity
// similarity, the same inlier bound), without moving it.
GeoreferenceResult FitToPriors(const GeoreferenceOptions& options,
                               const Reconstruction& reconstruction);

// A model in its priors' frame whose GNSS priors lie on a line
// (GeoreferenceOptions::min_cross_spread_sigmas) turned about the line
// through its centres' centroid by the attitude priors or the down
// direction, that turn noted in `result` (nothing done off a line). The
// global mapper's adjustments leave that turn free.
void ResolveRollAboutPriorLine(const GeoreferenceOptions& options,
                               Reconstruction* reconstruction,
                               GeoreferenceResult* result);

// Robust similarity (Umeyama inside RANSAC on 3-centre samples) from the
// registered camera centres to their GNSS priors, refitted on the inliers,
// its turn about a line of priors resolved (ResolveRollAboutPriorLine),
// and applied to the model when it succeeds; not when the inliers' priors
// spread too little to fix a scale (`failure` says so).
GeoreferenceResult GeoreferenceToPriors(const GeoreferenceOptions& options,
                                        Reconstruction* reconstruction);

}  // namespace obsfm
