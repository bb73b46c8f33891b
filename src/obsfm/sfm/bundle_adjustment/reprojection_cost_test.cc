#include "obsfm/sfm/bundle_adjustment/reprojection_cost.h"

#include <ceres/autodiff_cost_function.h>
#include <ceres/manifold.h>
#include <ceres/rotation.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace obsfm {
namespace {

// The reference: the templated projection every other module uses, through
// Ceres's quaternion rotation, differentiated by autodiff.
struct AutodiffReference {
  double observed[2];
  template <typename T>
  bool operator()(const T* camera, const T* pose, const T* point,
                  T* residual) const {
    T x[3];
    ceres::QuaternionRotatePoint(pose, point, x);
    for (int k = 0; k < 3; ++k) x[k] += pose[4 + k];
    T pixel[2];
    ProjectWithParams(camera, x, pixel);
    residual[0] = pixel[0] - T(observed[0]);
    residual[1] = pixel[1] - T(observed[1]);
    return true;
  }
};

struct Case {
  std::array<double, kNumCameraParams> camera;
  std::array<double, kPoseParams> pose;
  std::array<double, 3> point;
  double observed[2];
};

// A strongly distorted lens (a rig's real k), random poses and
// points in front of the camera out to the image corners.
Case RandomCase(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Case c;
  c.camera = {935 + 50 * u(rng),
              600 + 5 * u(rng),
              450 + 5 * u(rng),
              0.178,
              -0.475,
              1e-3 * u(rng),
              1e-3 * u(rng),
              0.402};
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(
          Eigen::AngleAxisd(
              3 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()))
          .normalized();
  const Eigen::Vector3d in_camera(0.6 * u(rng), 0.45 * u(rng), 1);
  const double depth = 50 + 40 * u(rng);
  const Eigen::Vector3d t(10 * u(rng), 10 * u(rng), 10 * u(rng));
  const Eigen::Vector3d X = q.inverse() * (depth * in_camera - t);
  c.pose = {q.w(), q.x(), q.y(), q.z(), t.x(), t.y(), t.z()};
  c.point = {X.x(), X.y(), X.z()};
  c.observed[0] = c.camera[kCx] + 3 * u(rng);
  c.observed[1] = c.camera[kCy] + 3 * u(rng);
  return c;
}

TEST(ReprojectionCost, ValuesAndJacobiansMatchAutodiff) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    Case c = RandomCase(rng);
    ceres::AutoDiffCostFunction<AutodiffReference, 2, kNumCameraParams,
                                kPoseParams, 3>
        reference(new AutodiffReference{{c.observed[0], c.observed[1]}});
    ReprojectionCost cost(c.observed[0], c.observed[1]);
    const double* params[3] = {c.camera.data(), c.pose.data(), c.point.data()};
    double r[2], r_ref[2];
    double jc[16], jp[14], jx[6], jc_ref[16], jp_ref[14], jx_ref[6];
    double* jacobians[3] = {jc, jp, jx};
    double* jacobians_ref[3] = {jc_ref, jp_ref, jx_ref};
    ASSERT_TRUE(cost.Evaluate(params, r, jacobians));
    ASSERT_TRUE(reference.Evaluate(params, r_ref, jacobians_ref));
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(r[k], r_ref[k], 1e-9);
    for (int k = 0; k < 16; ++k) EXPECT_NEAR(jc[k], jc_ref[k], 1e-7) << k;
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(jx[k], jx_ref[k], 1e-9) << k;
    // The quaternion's ambient derivatives differ (Ceres's rotation
    // normalises, ours is the unit polynomial); along the manifold they
    // must agree.
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus;
    ceres::QuaternionManifold().PlusJacobian(c.pose.data(), plus.data());
    using Pose2x7 = Eigen::Matrix<double, 2, 7, Eigen::RowMajor>;
    const Pose2x7 ours = Eigen::Map<Pose2x7>(jp);
    const Pose2x7 ref = Eigen::Map<Pose2x7>(jp_ref);
    const Eigen::Matrix<double, 2, 3> tangent = ours.leftCols<4>() * plus;
    const Eigen::Matrix<double, 2, 3> tangent_ref = ref.leftCols<4>() * plus;
    EXPECT_LT((tangent - tangent_ref).norm(), 1e-6 * tangent_ref.norm());
    EXPECT_LT((ours.rightCols<3>() - ref.rightCols<3>()).norm(), 1e-9);
  }
}

// The rotation's derivative against central differences along the manifold.
// The rolling-shutter residual's reference: the templated projection of
// rolling_shutter.h (one step from the observed row) by autodiff.
struct RollingShutterReference {
  double observed[2];
  double readout_s;
  int height;
  template <typename T>
  bool operator()(const T* camera, const T* pose, const T* motion,
                  const T* point, T* residual) const {
    T x[3];
    ceres::QuaternionRotatePoint(pose, point, x);
    for (int k = 0; k < 3; ++k) x[k] += pose[4 + k];
    T pixel[2];
    if (!ProjectRollingShutter(camera, x, motion, readout_s, height,
                               T(observed[1]), 1, pixel)) {
      return false;
    }
    residual[0] = pixel[0] - T(observed[0]);
    residual[1] = pixel[1] - T(observed[1]);
    return true;
  }
};

TEST(ReprojectionCost, RollingShutterJacobiansMatchAutodiff) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    Case c = RandomCase(rng);
    // Fast motions, so that every term of the chain through the row's time
    // shows: 1 rad/s, 30 m/s (and none at all once).
    std::array<double, kMotionParams> motion = {
        u(rng), u(rng), u(rng), 30 * u(rng), 30 * u(rng), 30 * u(rng)};
    if (trial == 0) motion.fill(0.0);
    const double readout = 0.05;
    const int height = 900;
    c.observed[1] = 450 + 400 * u(rng);
    ceres::AutoDiffCostFunction<RollingShutterReference, 2, kNumCameraParams,
                                kPoseParams, kMotionParams, 3>
        reference(new RollingShutterReference{
            {c.observed[0], c.observed[1]}, readout, height});
    RollingShutterReprojectionCost cost(c.observed[0], c.observed[1], readout,
                                        height);
    const double* params[4] = {c.camera.data(), c.pose.data(), motion.data(),
                               c.point.data()};
    double r[2], r_ref[2];
    double jc[16], jp[14], jm[12], jx[6];
    double jc_ref[16], jp_ref[14], jm_ref[12], jx_ref[6];
    double* jacobians[4] = {jc, jp, jm, jx};
    double* jacobians_ref[4] = {jc_ref, jp_ref, jm_ref, jx_ref};
    ASSERT_TRUE(cost.Evaluate(params, r, jacobians));
    ASSERT_TRUE(reference.Evaluate(params, r_ref, jacobians_ref));
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(r[k], r_ref[k], 1e-8);
    for (int k = 0; k < 16; ++k) {
      EXPECT_NEAR(jc[k], jc_ref[k], 1e-6 * (1 + std::abs(jc_ref[k]))) << k;
    }
    for (int k = 0; k < 12; ++k) {
      EXPECT_NEAR(jm[k], jm_ref[k], 1e-6 * (1 + std::abs(jm_ref[k]))) << k;
    }
    for (int k = 0; k < 6; ++k) {
      EXPECT_NEAR(jx[k], jx_ref[k], 1e-7 * (1 + std::abs(jx_ref[k]))) << k;
    }
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus;
    ceres::QuaternionManifold().PlusJacobian(c.pose.data(), plus.data());
    using Pose2x7 = Eigen::Matrix<double, 2, 7, Eigen::RowMajor>;
    const Pose2x7 ours = Eigen::Map<Pose2x7>(jp);
    const Pose2x7 ref = Eigen::Map<Pose2x7>(jp_ref);
    EXPECT_LT((ours.leftCols<4>() * plus - ref.leftCols<4>() * plus).norm(),
              1e-6 * (ref.leftCols<4>() * plus).norm());
    EXPECT_LT((ours.rightCols<3>() - ref.rightCols<3>()).norm(),
              1e-8 * (1 + ref.rightCols<3>().norm()));
  }
}

TEST(ReprojectionCost, RotationDerivativeMatchesFiniteDifferences) {
  std::mt19937 rng(11);
  const ceres::QuaternionManifold manifold;
  for (int trial = 0; trial < 50; ++trial) {
    Case c = RandomCase(rng);
    double r[2], jp[14];
    EvaluateReprojection(c.camera.data(), c.pose.data(), c.point.data(),
                         c.observed, r, nullptr, jp, nullptr);
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus;
    manifold.PlusJacobian(c.pose.data(), plus.data());
    using Pose2x7 = Eigen::Matrix<double, 2, 7, Eigen::RowMajor>;
    const Eigen::Matrix<double, 2, 3> tangent =
        Eigen::Map<Pose2x7>(jp).leftCols<4>() * plus;
    const double h = 1e-6;
    for (int axis = 0; axis < 3; ++axis) {
      double delta[3] = {0, 0, 0}, r_plus[2], r_minus[2];
      std::array<double, kPoseParams> moved = c.pose;
      delta[axis] = h;
      manifold.Plus(c.pose.data(), delta, moved.data());
      EvaluateReprojection(c.camera.data(), moved.data(), c.point.data(),
                           c.observed, r_plus, nullptr, nullptr, nullptr);
      delta[axis] = -h;
      manifold.Plus(c.pose.data(), delta, moved.data());
      EvaluateReprojection(c.camera.data(), moved.data(), c.point.data(),
                           c.observed, r_minus, nullptr, nullptr, nullptr);
      for (int k = 0; k < 2; ++k) {
        const double numeric = (r_plus[k] - r_minus[k]) / (2 * h);
        EXPECT_NEAR(tangent(k, axis), numeric, 1e-4 * (1 + std::abs(numeric)));
      }
    }
  }
}

TEST(ReprojectionCost, FixedVariantsAgreeWithTheFullCost) {
  std::mt19937 rng(3);
  const Case c = RandomCase(rng);
  ReprojectionCost full(c.observed[0], c.observed[1]);
  FixedCameraReprojectionCost fixed_camera(c.observed[0], c.observed[1],
                                           c.camera);
  FixedPoseReprojectionCost fixed_pose(c.observed[0], c.observed[1], c.camera,
                                       c.pose);
  const double* params[3] = {c.camera.data(), c.pose.data(), c.point.data()};
  double r[2], jc[16], jp[14], jx[6];
  double* jacobians[3] = {jc, jp, jx};
  ASSERT_TRUE(full.Evaluate(params, r, jacobians));
  double r1[2], jp1[14], jx1[6];
  double* j1[2] = {jp1, jx1};
  ASSERT_TRUE(fixed_camera.Evaluate(params + 1, r1, j1));
  double r2[2], jx2[6];
  double* j2[1] = {jx2};
  ASSERT_TRUE(fixed_pose.Evaluate(params + 2, r2, j2));
  for (int k = 0; k < 2; ++k) {
    EXPECT_DOUBLE_EQ(r1[k], r[k]);
    EXPECT_DOUBLE_EQ(r2[k], r[k]);
  }
  for (int k = 0; k < 14; ++k) EXPECT_DOUBLE_EQ(jp1[k], jp[k]);
  for (int k = 0; k < 6; ++k) {
    EXPECT_DOUBLE_EQ(jx1[k], jx[k]);
    EXPECT_DOUBLE_EQ(jx2[k], jx[k]);
  }
}

TEST(ReprojectionCost, PointBehindTheCameraGetsALargeResidualAndNoGradient) {
  std::mt19937 rng(5);
  Case c = RandomCase(rng);
  // Mirror the point through the camera centre.
  const Eigen::Quaterniond q(c.pose[0], c.pose[1], c.pose[2], c.pose[3]);
  const Eigen::Vector3d t(c.pose[4], c.pose[5], c.pose[6]);
  const Eigen::Vector3d x = q * Eigen::Map<Eigen::Vector3d>(c.point.data()) + t;
  const Eigen::Vector3d behind = q.inverse() * (-x - t);
  double r[2], jx[6];
  EvaluateReprojection(c.camera.data(), c.pose.data(), behind.data(),
                       c.observed, r, nullptr, nullptr, jx);
  EXPECT_EQ(r[0], 1e6);
  EXPECT_EQ(r[1], 1e6);
  for (double v : jx) EXPECT_EQ(v, 0.0);
}

}  // namespace
}  // namespace obsfm
