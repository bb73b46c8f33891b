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

// Equation (1) of the paper: the pose of rig camera i at exposure j from the
// platform pose {R_j, T_j} (R_j = platform_from_world, T_j = platform
// position) and the relative pose {r_i, t_i} (r_i = cam_from_platform, t_i =
// lever arm in the platform frame): {r_i R_j, R_j^T t_i + T_j}.
CameraPose RigCameraPose(const Eigen::Matrix3d& world_from_platform,
                         const Eigen::Vector3d& platform_position,
                         const Eigen::Matrix3d& platform_from_camera,
                         const Eigen::Vector3d& lever_arm);

}  // namespace obsfm
