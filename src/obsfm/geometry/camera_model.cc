#include "obsfm/geometry/camera_model.h"

#include <Eigen/Dense>

namespace obsfm {

bool CameraIntrinsics::HasDistortion() const {
  return k1 != 0.0 || k2 != 0.0 || k3 != 0.0 || p1 != 0.0 || p2 != 0.0;
}

Eigen::Vector2d CameraIntrinsics::Distort(const Eigen::Vector2d& u) const {
  const double x = u.x(), y = u.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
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
  const Eigen::Vector2d d =
      Distort(point_in_camera.head<2>() / point_in_camera.z());
  return {focal_px * d.x() + cx, focal_px * d.y() + cy};
}

}  // namespace obsfm
