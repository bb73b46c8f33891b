#include "obsfm/priors/camera_pose.h"

namespace obsfm {

CameraPose RigCameraPose(const Eigen::Matrix3d& world_from_platform,
                         const Eigen::Vector3d& platform_position,
                         const Eigen::Matrix3d& platform_from_camera,
                         const Eigen::Vector3d& lever_arm) {
  const Eigen::Matrix3d platform_from_world = world_from_platform.transpose();
  const Eigen::Matrix3d cam_from_platform = platform_from_camera.transpose();
  CameraPose pose;
  pose.cam_from_world = cam_from_platform * platform_from_world;
  pose.center = platform_from_world.transpose() * lever_arm + platform_position;
  return pose;
}

}  // namespace obsfm
