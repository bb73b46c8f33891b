#pragma once

#include <Eigen/Core>

namespace obsfm {

// Pose of a camera in the world (local ENU) frame, COLMAP naming:
// x_cam = cam_from_world * (x_world - center).
struct CameraPose {
  Eigen::Matrix3d cam_from_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();

  Eigen::Matrix3d WorldFromCam() const { return cam_from_world.transpose(); }
  // COLMAP's translation: t = -R c.
  Eigen::Vector3d Translation() const { return -cam_from_world * center; }
  // Optical axis (camera +z) in world coordinates.
  Eigen::Vector3d ViewingDirection() const {
    return cam_from_world.row(2).transpose();
  }
};

}  // namespace obsfm
