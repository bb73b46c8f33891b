#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>

#include "obsfm/geometry/camera_model.h"

namespace obsfm {

// A rolling-shutter camera reads its rows one after another during
// `readout_s`; the camera moves meanwhile. obsfm's model (as OpenSfM's and
// Pix4D's): the pose of an image is the pose when its middle row is read,
// t = 0, and row y (pixel coordinates, COLMAP convention) is read at
//   t(y) = readout_s * (y - height / 2) / height.
// The image moves at constant velocity during the readout, both velocities
// in the camera frame at t = 0 (so a similarity of the model scales the
// linear one and leaves the angular one alone):
//   x(t) = Exp(angular * t) * (x0 - linear * t),
// where x0 = cam_from_world * X is the point in the camera at t = 0.
// ImageMotion holds (angular rad/s, linear model units/s), the layout of
// its bundle-adjustment parameter block.
constexpr int kMotionParams = 6;
using ImageMotion = std::array<double, kMotionParams>;

// The time row `row` is read, on any scalar type (RowTime for doubles: an
// integer row must not deduce integer arithmetic).
template <typename T>
T RowTimeOf(const T& row, int height, double readout_s) {
  return T(readout_s) * (row - T(0.5 * height)) / T(height);
}
inline double RowTime(double row, int height, double readout_s) {
  return RowTimeOf<double>(row, height, readout_s);
}

// Rotates `x` by the rotation vector `w` (angle-axis), on any scalar type;
// a series near zero keeps the derivatives finite there.
template <typename T>
void RotateByVector(const T* w, const T* x, T* out) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
  const T cross[3] = {w[1] * x[2] - w[2] * x[1], w[2] * x[0] - w[0] * x[2],
                      w[0] * x[1] - w[1] * x[0]};
  const T dot = w[0] * x[0] + w[1] * x[1] + w[2] * x[2];
  T a, b;  // sin(theta) / theta, (1 - cos(theta)) / theta^2
  if (theta2 > T(1e-8)) {
    const T theta = sqrt(theta2);
    a = sin(theta) / theta;
    b = (T(1) - cos(theta)) / theta2;
  } else {
    a = T(1) - theta2 / T(6);
    b = T(0.5) - theta2 / T(24);
  }
  // Rodrigues: x cos + (w x x) sin/theta + w (w.x)(1 - cos)/theta^2.
  const T c = T(1) - b * theta2;  // cos(theta)
  for (int k = 0; k < 3; ++k) {
    out[k] = c * x[k] + a * cross[k] + b * w[k] * dot;
  }
}

// The camera-frame point at time t of a point at x0 at time 0.
template <typename T>
void MovingCameraPoint(const T* x0, const T* motion, const T& t, T* x) {
  const T moved[3] = {x0[0] - motion[3] * t, x0[1] - motion[4] * t,
                      x0[2] - motion[5] * t};
  const T w[3] = {motion[0] * t, motion[1] * t, motion[2] * t};
  RotateByVector(w, moved, x);
}

// The pixel of camera-frame point x0 (at t = 0) in a rolling-shutter image:
// read at the time of the row it lands on, found by `steps` fixed-point
// steps from `start_row` (a bundle adjustment starts at the observed row,
// where one step is exact to a fraction of the residual times the shear
// over the image height). False when the point is at or behind the camera.
template <typename T>
bool ProjectRollingShutter(const T* params, const T* x0, const T* motion,
                           double readout_s, int height, const T& start_row,
                           int steps, T* pixel) {
  T row = start_row;
  for (int s = 0; s <= steps; ++s) {
    const T t = RowTimeOf(row, height, readout_s);
    T x[3];
    MovingCameraPoint(x0, motion, t, x);
    if (!(x[2] > T(1e-12))) return false;
    ProjectWithParams(params, x, pixel);
    row = pixel[1];
  }
  return true;
}

// The same for a camera and a double-valued point, from the global-shutter
// pixel to convergence.
bool ProjectRollingShutterPixel(const CameraIntrinsics& camera,
                                const Eigen::Vector3d& x0,
                                const ImageMotion& motion, double readout_s,
                                Eigen::Vector2d* pixel);

// Exp(angular t): the turn of the camera frame from time 0 to t, of the
// velocities motion[kMotionParams].
Eigen::Matrix3d TurnAtTime(const double* motion, double t);

// cam_from_world at time t of an image with pose (R, T) at t = 0:
// rotation Exp(angular t) R, translation Exp(angular t) (T - linear t).
void CamFromWorldAtTime(const Eigen::Matrix3d& rotation,
                        const Eigen::Vector3d& translation,
                        const ImageMotion& motion, double t,
                        Eigen::Matrix3d* rotation_t,
                        Eigen::Vector3d* translation_t);

// The longest plausible readout, seconds: a frame read in more than a second
// is not a stills camera's rolling shutter.
inline constexpr double kMaxReadoutS = 1.0;

}  // namespace obsfm
