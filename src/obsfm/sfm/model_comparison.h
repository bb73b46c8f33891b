#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <string>

#include "obsfm/scene/reconstruction.h"

namespace obsfm {

// A camera pose for comparisons: cam_from_world rotation and centre.
struct PoseSample {
  Eigen::Quaterniond cam_from_world = Eigen::Quaterniond::Identity();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
};

// Pose differences over the images two sets have in common, after the
// similarity that best aligns the estimate's centres to the reference's
// (least squares, Umeyama).
struct PoseComparison {
  size_t common_images = 0;
  double position_rmse = 0, position_max = 0;  // reference units
  double rotation_rmse_deg = 0, rotation_max_deg = 0;
  double reference_extent = 0;  // largest side of the reference's box
  Sim3d reference_from_estimate;
};

// Reference centres on a line (one strip) fix the similarity but for its
// turn about the line: that is taken from the rotations. Without `align`
// the poses are compared as they are (an estimate in the reference's
// frame). Throws std::invalid_argument with fewer than 3 common images.
PoseComparison ComparePoses(const std::map<std::string, PoseSample>& reference,
                            const std::map<std::string, PoseSample>& estimate,
                            bool align = true);

// The registered images of a model by name.
std::map<std::string, PoseSample> PoseSamplesOf(const Reconstruction& model);

}  // namespace obsfm
