#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "obsfm/scene/reconstruction.h"

namespace obsfm {

// The relative poses (camera 2 from camera 1, unit baseline) that a pair's
// normalised correspondences (x/z, y/z) admit: the essential matrix's, then
// the decompositions of their homography. A scene close to a plane (mostly
// ground, seen by an oblique camera) leaves the essential matrix nearly
// ambiguous and RANSAC may settle on the wrong twin: the first pair of a
// 1000-image synthetic block came out 14 deg off, and its bundle adjustment
// stopped in that basin at 0.62 px where the true poses fit at 0.36 px. The
// caller adjusts each hypothesis and keeps the best fit. `threshold`: the
// RANSAC inlier distance in normalised units. Empty when no essential
// matrix is found.
std::vector<Rigid3d> RelativePoseHypotheses(const std::vector<cv::Point2d>& n1,
                                            const std::vector<cv::Point2d>& n2,
                                            double threshold);

}  // namespace obsfm
