#include "obsfm/geometry/rolling_shutter.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace obsfm {
namespace {

CameraIntrinsics Camera(double k1 = 0) {
  CameraIntrinsics c;
  c.width = 1000;
  c.height = 600;
  c.focal_px = 800;
  c.cx = 500;
  c.cy = 300;
  c.k1 = k1;
  return c;
}

TEST(RollingShutterTest, RowTimeIsZeroAtTheMiddleRowAndSpansTheReadout) {
  EXPECT_DOUBLE_EQ(RowTime(300, 600, 0.03), 0.0);
  EXPECT_DOUBLE_EQ(RowTime(0, 600, 0.03), -0.015);
  EXPECT_DOUBLE_EQ(RowTime(600, 600, 0.03), 0.015);
}

TEST(RollingShutterTest, RotateByVectorIsTheAngleAxisRotation) {
  const Eigen::Vector3d x(0.3, -1.2, 2.0);
  for (const double angle : {0.0, 1e-7, 1e-3, 0.4, 2.5}) {
    const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -0.5).normalized();
    const Eigen::Vector3d w = angle * axis;
    Eigen::Vector3d out;
    RotateByVector(w.data(), x.data(), out.data());
    const Eigen::Vector3d want = Eigen::AngleAxisd(angle, axis) * x;
    EXPECT_LT((out - want).norm(), 1e-12) << angle;
  }
}

TEST(RollingShutterTest, NoMotionIsTheGlobalShutterPixel) {
  const CameraIntrinsics camera = Camera(-0.1);
  const Eigen::Vector3d x0(3, -2, 40);
  Eigen::Vector2d pixel;
  ASSERT_TRUE(
      ProjectRollingShutterPixel(camera, x0, ImageMotion{}, 0.04, &pixel));
  EXPECT_LT((pixel - camera.ProjectToPixel(x0)).norm(), 1e-12);
}

// Moving along the camera's x axis at v shifts a point by -v t / z: its row
// stays the global-shutter row, so the column is known in closed form.
TEST(RollingShutterTest, SidewaysMotionShiftsEachRowByItsTime) {
  const CameraIntrinsics camera = Camera();
  const double readout = 0.05, v = 12.0, z = 60.0;
  const Eigen::Vector3d x0(-6, 15, z);  // row 300 + 800 * 15 / 60 = 500
  Eigen::Vector2d pixel;
  ASSERT_TRUE(ProjectRollingShutterPixel(camera, x0, {0, 0, 0, v, 0, 0},
                                         readout, &pixel));
  const double t = readout * (500.0 - 300.0) / 600.0;
  EXPECT_NEAR(pixel.y(), 500.0, 1e-9);
  EXPECT_NEAR(pixel.x(), 500.0 + 800.0 * (-6 - v * t) / z, 1e-9);
}

// A pitch rate moves the row itself: the pixel found is the projection at
// the time of its own row.
TEST(RollingShutterTest, PixelIsReadAtTheTimeOfItsOwnRow) {
  const CameraIntrinsics camera = Camera(-0.15);
  const ImageMotion motion{0.6, -0.2, 0.3, 4.0, -3.0, 1.0};
  const double readout = 0.045;
  for (const Eigen::Vector3d& x0 :
       {Eigen::Vector3d(5, 9, 50), Eigen::Vector3d(-12, -10, 45)}) {
    Eigen::Vector2d pixel;
    ASSERT_TRUE(
        ProjectRollingShutterPixel(camera, x0, motion, readout, &pixel));
    const double t = RowTime(pixel.y(), camera.height, readout);
    Eigen::Vector3d x;
    MovingCameraPoint(x0.data(), motion.data(), t, x.data());
    EXPECT_LT((camera.ProjectToPixel(x) - pixel).norm(), 1e-6);
    EXPECT_GT((camera.ProjectToPixel(x0) - pixel).norm(), 1.0);
  }
}

TEST(RollingShutterTest, CamFromWorldAtTimeMovesThePointAsTheModelSays) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, 1, 0.1).normalized())
          .toRotationMatrix();
  const Eigen::Vector3d T(4, -8, 30);
  const ImageMotion motion{0.3, 0.1, -0.5, 10, 2, -1};
  const Eigen::Vector3d X(20, 5, -3);
  const double t = 0.017;
  Eigen::Matrix3d Rt;
  Eigen::Vector3d Tt;
  CamFromWorldAtTime(R, T, motion, t, &Rt, &Tt);
  const Eigen::Vector3d x0 = R * X + T;
  Eigen::Vector3d want;
  MovingCameraPoint(x0.data(), motion.data(), t, want.data());
  EXPECT_LT((Rt * X + Tt - want).norm(), 1e-12);
}

}  // namespace
}  // namespace obsfm
