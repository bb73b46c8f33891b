#include "obsfm/geometry/camera_model.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace obsfm {

bool CameraIntrinsics::HasDistortion() const {
  return k1 != 0.0 || k2 != 0.0 || k3 != 0.0 || p1 != 0.0 || p2 != 0.0;
}

double CameraIntrinsics::CornerRadius() const {
  return std::hypot(std::max(cx, width - cx), std::max(cy, height - cy)) /
         focal_px;
}

std::array<double, kNumCameraParams> CameraIntrinsics::Params() const {
  return {focal_px, cx, cy, k1, k2, p1, p2, k3};
}

void CameraIntrinsics::SetParams(const double* p) {
  focal_px = p[kFocal];
  cx = p[kCx];
  cy = p[kCy];
  k1 = p[kK1];
  k2 = p[kK2];
  p1 = p[kP1];
  p2 = p[kP2];
  k3 = p[kK3];
}

Eigen::Vector2d CameraIntrinsics::Distort(const Eigen::Vector2d& u) const {
  const auto params = Params();
  Eigen::Vector2d d;
  DistortNormalised(params.data(), u.x(), u.y(), &d.x(), &d.y());
  return d;
}

Eigen::Vector2d CameraIntrinsics::Undistort(const Eigen::Vector2d& d) const {
  if (!HasDistortion()) return d;
  Eigen::Vector2d u = d;
  constexpr double kStep = 1e-7;
  for (int iter = 0; iter < 100; ++iter) {
    const Eigen::Vector2d residual = Distort(u) - d;
    if (residual.squaredNorm() < 1e-26) break;
    Eigen::Matrix2d jacobian;
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d h = Eigen::Vector2d::Zero();
      h[k] = kStep;
      jacobian.col(k) = (Distort(u + h) - Distort(u - h)) / (2.0 * kStep);
    }
    u -= jacobian.partialPivLu().solve(residual);
  }
  return u;
}

Eigen::Vector3d CameraIntrinsics::PixelToRay(
    const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d distorted((pixel.x() - cx) / focal_px,
                                  (pixel.y() - cy) / focal_px);
  const Eigen::Vector2d u = Undistort(distorted);
  return {u.x(), u.y(), 1.0};
}

Eigen::Vector2d CameraIntrinsics::ProjectToPixel(
    const Eigen::Vector3d& point_in_camera) const {
  const auto params = Params();
  Eigen::Vector2d pixel;
  ProjectWithParams(params.data(), point_in_camera.data(), pixel.data());
  return pixel;
}

double CameraIntrinsics::PixelError(const Eigen::Vector3d& point_in_camera,
                                    const Eigen::Vector2d& observed) const {
  if (point_in_camera.z() <= 1e-12) {
    return std::numeric_limits<double>::infinity();
  }
  return (ProjectToPixel(point_in_camera) - observed).norm();
}

}  // namespace obsfm
