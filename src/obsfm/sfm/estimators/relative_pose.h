#pragma once

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <vector>

#include "obsfm/scene/reconstruction.h"

namespace obsfm {

// The relative poses (camera 2 from camera 1, unit baseline) that a pair's
// normalised correspondences (x/z, y/z) admit: the essential matrix's, then
// the decompositions of their homography. A scene close to a plane (mostly
// ground, seen by an oblique camera) leaves the essential matrix nearly
// ambiguous and RANSAC may settle on the wrong twin, whose bundle
// adjustment stops in that basin at a worse fit than the true poses'. The
// caller adjusts each hypothesis and keeps the best fit. `threshold`: the
// RANSAC inlier distance in normalised units. Empty when no essential
// matrix is found.
// with_homography false: the essential matrix's pose only (the twins cost
// a homography RANSAC more). method: OpenCV's robust estimator.
std::vector<Rigid3d> RelativePoseHypotheses(const std::vector<cv::Point2d>& n1,
                                            const std::vector<cv::Point2d>& n2,
                                            double threshold,
                                            bool with_homography = true,
                                            int method = cv::RANSAC);

// Sampson distance of a normalised correspondence (x1, x2) to the
// essential matrix of cam2_from_cam1 (normalised units).
double SampsonDistance(const Rigid3d& cam2_from_cam1, const Eigen::Vector2d& x1,
                       const Eigen::Vector2d& x2);

// A relative pose refined on its correspondences: Sampson distances with a
// Cauchy loss at `threshold` / 4 (normalised units), rotation and baseline
// direction free, on the correspondences within `threshold`, twice (the
// inliers again after the first). OpenCV's RANSAC returns the pose of its
// best minimal sample: on a synthetic oblique block with 0.5 px noise and
// 10 % wrong matches its rotations were degrees off where the refined ones
// are hundredths. Returns the inliers of the refined pose.
size_t RefineRelativePose(const std::vector<Eigen::Vector2d>& x1,
                          const std::vector<Eigen::Vector2d>& x2,
                          double threshold, Rigid3d* cam2_from_cam1);

}  // namespace obsfm
