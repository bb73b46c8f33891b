#pragma once

#include <ceres/sized_cost_function.h>

#include <array>

#include "obsfm/geometry/camera_model.h"
#include "obsfm/geometry/rolling_shutter.h"

namespace obsfm {

// The reprojection residual of bundle adjustment (pixel - observation) with
// hand-written derivatives. Autodiff carried 18-wide dual numbers through
// the distortion polynomial and dominated the mapper's profile with the
// Schur elimination; the closed form costs a fraction of it.
//
// Blocks: camera[kNumCameraParams], pose[7] = cam_from_world as the unit
// quaternion (w, x, y, z) then the translation, point[3]. The quaternion's
// derivative is that of the unit-quaternion rotation polynomial: along the
// unit sphere (Ceres's QuaternionManifold) it is the rotation's. A point at
// or behind the camera gets a large constant residual and zero derivatives.
constexpr int kPoseParams = 7;

// Residual and, for each non-null pointer, the row-major 2 x N Jacobian.
void EvaluateReprojection(const double* camera, const double* pose,
                          const double* point, const double* observed,
                          double* residual, double* d_camera, double* d_pose,
                          double* d_point);

// Camera, pose and point all refined.
class ReprojectionCost final
    : public ceres::SizedCostFunction<2, kNumCameraParams, kPoseParams, 3> {
 public:
  ReprojectionCost(double x, double y) : observed_{x, y} {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  std::array<double, 2> observed_;
};

// A rolling-shutter image (rolling_shutter.h): blocks camera, pose,
// motion[kMotionParams] (the image's velocities) and point; the point read
// at the time of the row it lands on, one fixed-point step from the
// observed row, and the Jacobian exact through that step.
class RollingShutterReprojectionCost final
    : public ceres::SizedCostFunction<2, kNumCameraParams, kPoseParams,
                                      kMotionParams, 3> {
 public:
  RollingShutterReprojectionCost(double x, double y, double readout_s,
                                 int height)
      : observed_{x, y}, readout_s_(readout_s), height_(height) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  std::array<double, 2> observed_;
  double readout_s_;
  int height_;
};

// Intrinsics held: pose and point.
class FixedCameraReprojectionCost final
    : public ceres::SizedCostFunction<2, kPoseParams, 3> {
 public:
  FixedCameraReprojectionCost(double x, double y,
                              const std::array<double, kNumCameraParams>& cam)
      : observed_{x, y}, camera_(cam) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  std::array<double, 2> observed_;
  std::array<double, kNumCameraParams> camera_;
};

// Intrinsics and pose held: the point alone (a local adjustment's points
// seen from the images outside it).
class FixedPoseReprojectionCost final : public ceres::SizedCostFunction<2, 3> {
 public:
  FixedPoseReprojectionCost(double x, double y,
                            const std::array<double, kNumCameraParams>& cam,
                            const std::array<double, kPoseParams>& pose);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  std::array<double, 2> observed_;
  std::array<double, kNumCameraParams> camera_;
  // The held pose as a matrix, converted once: the quaternion's rotation
  // need not be redone at every evaluation (Ceres's per-residual overhead
  // dominates here; no gain of its own was measurable).
  std::array<double, 9> rotation_;  // column-major
  std::array<double, 3> translation_;
};

}  // namespace obsfm
