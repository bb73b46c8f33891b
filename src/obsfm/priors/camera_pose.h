#pragma once

#include <Eigen/Core>

#include "obsfm/scene/camera_pose.h"

namespace obsfm {

// Equation (1) of the paper: the pose of rig camera i at exposure j from the
// platform pose {R_j, T_j} (R_j = platform_from_world, T_j = platform
// position) and the relative pose {r_i, t_i} (r_i = cam_from_platform, t_i =
// lever arm in the platform frame): {r_i R_j, R_j^T t_i + T_j}.
CameraPose RigCameraPose(const Eigen::Matrix3d& world_from_platform,
                         const Eigen::Vector3d& platform_position,
                         const Eigen::Matrix3d& platform_from_camera,
                         const Eigen::Vector3d& lever_arm);

}  // namespace obsfm
