#include "obsfm/priors/attitude.h"

#include <cmath>

#include "obsfm/geometry/rotation.h"

namespace obsfm {
namespace {

// ENU <- NED: east = y_ned, north = x_ned, up = -z_ned.
Eigen::Matrix3d EnuFromNed() {
  Eigen::Matrix3d m;
  m << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  return m;
}

Eigen::Matrix3d ZyxRotation(double yaw, double pitch, double roll) {
  return RotZ(DegToRad(yaw)) * RotY(DegToRad(pitch)) * RotX(DegToRad(roll));
}

}  // namespace

Eigen::Matrix3d WorldFromPlatform(double yaw, double pitch, double roll) {
  return EnuFromNed() * ZyxRotation(yaw, pitch, roll);
}

Eigen::Matrix3d PlatformFromNadirCamera() {
  // Columns: camera x, y, z axes in platform coordinates.
  Eigen::Matrix3d m;
  m.col(0) = Eigen::Vector3d(0, 1, 0);   // image right = right wing
  m.col(1) = Eigen::Vector3d(-1, 0, 0);  // image down = toward the tail
  m.col(2) = Eigen::Vector3d(0, 0, 1);   // optical axis = down
  return m;
}

Eigen::Matrix3d PlatformFromCamera(double mount_yaw, double mount_pitch,
                                   double mount_roll) {
  return ZyxRotation(mount_yaw, mount_pitch, -mount_roll) *
         PlatformFromNadirCamera();
}

Eigen::Matrix3d WorldFromCameraOpk(double omega, double phi, double kappa) {
  const Eigen::Matrix3d world_from_photo =
      RotX(DegToRad(omega)) * RotY(DegToRad(phi)) * RotZ(DegToRad(kappa));
  // Photogrammetric camera (y up, z back) -> computer-vision camera.
  return world_from_photo * Eigen::Vector3d(1, -1, -1).asDiagonal();
}

Eigen::Matrix3d WorldFromCameraGimbal(double yaw, double pitch, double roll) {
  // Gimbal frame (x forward = optical axis, y right, z down) <- camera frame.
  Eigen::Matrix3d gimbal_from_camera;
  gimbal_from_camera.col(0) = Eigen::Vector3d(0, 1, 0);  // image right
  gimbal_from_camera.col(1) = Eigen::Vector3d(0, 0, 1);  // image down
  gimbal_from_camera.col(2) = Eigen::Vector3d(1, 0, 0);  // optical axis
  return EnuFromNed() * ZyxRotation(yaw, pitch, roll) * gimbal_from_camera;
}

double HeadingOfDirection(const Eigen::Vector2d& east_north) {
  double heading = RadToDeg(std::atan2(east_north.x(), east_north.y()));
  if (heading < 0) heading += 360.0;
  return heading;
}

}  // namespace obsfm
