#include "obsfm/geometry/rolling_shutter.h"

#include <Eigen/Geometry>
#include <cmath>

namespace obsfm {

bool ProjectRollingShutterPixel(const CameraIntrinsics& camera,
                                const Eigen::Vector3d& x0,
                                const ImageMotion& motion, double readout_s,
                                Eigen::Vector2d* pixel) {
  if (x0.z() <= 1e-12) return false;
  const auto params = camera.Params();
  double row = camera.ProjectToPixel(x0).y();
  // Each step shrinks the row's error by the shear over the image height
  // (a few hundredths): a handful reach double precision.
  for (int step = 0; step < 12; ++step) {
    if (!ProjectRollingShutter(params.data(), x0.data(), motion.data(),
                               readout_s, camera.height, row, 0,
                               pixel->data())) {
      return false;
    }
    if (std::abs(pixel->y() - row) < 1e-10) break;
    row = pixel->y();
  }
  return true;
}

Eigen::Matrix3d TurnAtTime(const double* motion, double t) {
  const Eigen::Vector3d w =
      Eigen::Vector3d(motion[0], motion[1], motion[2]) * t;
  const double angle = w.norm();
  return angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                   : Eigen::Matrix3d::Identity();
}

void CamFromWorldAtTime(const Eigen::Matrix3d& rotation,
                        const Eigen::Vector3d& translation,
                        const ImageMotion& motion, double t,
                        Eigen::Matrix3d* rotation_t,
                        Eigen::Vector3d* translation_t) {
  const Eigen::Matrix3d turn = TurnAtTime(motion.data(), t);
  *rotation_t = turn * rotation;
  *translation_t =
      turn *
      (translation - Eigen::Vector3d(motion[3], motion[4], motion[5]) * t);
}

}  // namespace obsfm
