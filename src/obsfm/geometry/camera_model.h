#pragma once

#include <Eigen/Core>
#include <array>

namespace obsfm {

// The paper's 8-parameter camera: one focal length, principal point, radial
// k1 k2 k3 and tangential p1 p2. It is OpenCV's model with fx = fy, and
// COLMAP's FULL_OPENCV with k4 = k5 = k6 = 0. Pixel coordinates follow COLMAP:
// the origin is the top-left corner of the top-left pixel, so the centre of
// that pixel is (0.5, 0.5) and an image spans [0, width] x [0, height].
// The model's parameters as one array (a Ceres parameter block).
enum CameraParam {
  kFocal,
  kCx,
  kCy,
  kK1,
  kK2,
  kP1,
  kP2,
  kK3,
  kNumCameraParams
};

// Distortion of normalised undistorted coordinates, on any scalar type (the
// one definition both CameraIntrinsics and bundle adjustment use).
template <typename T>
void DistortNormalised(const T* params, const T& x, const T& y, T* xd, T* yd) {
  const T r2 = x * x + y * y;
  const T radial =
      T(1) + r2 * (params[kK1] + r2 * (params[kK2] + r2 * params[kK3]));
  *xd = x * radial + T(2) * params[kP1] * x * y +
        params[kP2] * (r2 + T(2) * x * x);
  *yd = y * radial + params[kP1] * (r2 + T(2) * y * y) +
        T(2) * params[kP2] * x * y;
}

// Camera-frame point (z > 0) -> pixel, on any scalar type.
template <typename T>
void ProjectWithParams(const T* params, const T* point_in_camera, T* pixel) {
  T xd, yd;
  DistortNormalised(params, point_in_camera[0] / point_in_camera[2],
                    point_in_camera[1] / point_in_camera[2], &xd, &yd);
  pixel[0] = params[kFocal] * xd + params[kCx];
  pixel[1] = params[kFocal] * yd + params[kCy];
}

struct CameraIntrinsics {
  int width = 0;
  int height = 0;
  double focal_px = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  double k1 = 0.0, k2 = 0.0, k3 = 0.0;
  double p1 = 0.0, p2 = 0.0;

  bool HasDistortion() const;
  // Distance from the principal point to the farthest image corner over the
  // focal length: the radius out to which the radial distortion must hold
  // (in distorted coordinates; the checks and priors on the distortion
  // curve take it as the radius of the polynomial).
  double CornerRadius() const;
  std::array<double, kNumCameraParams> Params() const;
  void SetParams(const double* params);

  // Normalised undistorted coordinates (x/z, y/z) -> distorted normalised.
  Eigen::Vector2d Distort(const Eigen::Vector2d& undistorted) const;
  // Inverse of Distort by Newton iteration (converges to 1e-12 for the
  // distortion of real lenses inside the image).
  Eigen::Vector2d Undistort(const Eigen::Vector2d& distorted) const;

  // Pixel -> unit-less ray (x, y, 1) in the camera frame (x right, y down,
  // z forward), distortion removed.
  Eigen::Vector3d PixelToRay(const Eigen::Vector2d& pixel) const;
  // Camera-frame point (z > 0) -> pixel, distortion applied.
  Eigen::Vector2d ProjectToPixel(const Eigen::Vector3d& point_in_camera) const;
  // Pixels between the projection of a camera-frame point and an
  // observation; infinite at or behind the camera (no projection there).
  double PixelError(const Eigen::Vector3d& point_in_camera,
                    const Eigen::Vector2d& observed) const;
};

}  // namespace obsfm
