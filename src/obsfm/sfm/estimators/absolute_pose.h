#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "obsfm/geometry/camera_model.h"
#include "obsfm/scene/reconstruction.h"

namespace obsfm {

// A camera's pose from 2D-3D correspondences: P3P (OpenCV's AP3P) inside
// RANSAC on undistorted normalised rays, then Levenberg-Marquardt on the
// inliers. Empty when RANSAC fails or finds fewer than min_inliers within
// max_error_px; `num_inliers` (optional) gets RANSAC's count either way.
std::optional<Rigid3d> EstimateAbsolutePose(
    const CameraIntrinsics& camera, const std::vector<Eigen::Vector2d>& pixels,
    const std::vector<Eigen::Vector3d>& points, double max_error_px,
    size_t min_inliers, size_t* num_inliers = nullptr);

// A camera's pose from 2D-3D correspondences, started from a pose known
// roughly (an image's GNSS and attitude priors) rather than drawn by
// RANSAC: Levenberg-Marquardt on the correspondences within a bound that
// starts at a fifth of the focal length and halves down to max_error_px,
// each round from the last one's pose. Empty when fewer than min_inliers
// end within max_error_px; `num_inliers` (optional) gets that count.
std::optional<Rigid3d> RefineAbsolutePoseFrom(
    const CameraIntrinsics& camera, const std::vector<Eigen::Vector2d>& pixels,
    const std::vector<Eigen::Vector3d>& points, const Rigid3d& start,
    double max_error_px, size_t min_inliers, size_t* num_inliers = nullptr);

}  // namespace obsfm
