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

struct GeoreferenceOptions {
  // Inlier distance of a camera centre to its prior; 0: 3 x the norm of the
  // prior's standard deviations.
  double max_error_m = 0.0;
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
};

// The fit of a model already in the priors' frame (the global mapper's) to
// its GNSS priors, reported as GeoreferenceToPriors reports it (identity
// similarity, the same inlier bound), without moving it.
GeoreferenceResult FitToPriors(const GeoreferenceOptions& options,
                               const Reconstruction& reconstruction);

// Robust similarity (Umeyama inside RANSAC on 3-centre samples) from the
// registered camera centres to their GNSS priors, refitted on the inliers and
// applied to the model when it succeeds.
GeoreferenceResult GeoreferenceToPriors(const GeoreferenceOptions& options,
                                        Reconstruction* reconstruction);

}  // namespace obsfm
