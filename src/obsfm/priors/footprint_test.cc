#include "obsfm/priors/footprint.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>

#include "obsfm/priors/attitude.h"
#include "obsfm/priors/rig.h"

namespace obsfm {
namespace {

double Deg(double d) { return d * M_PI / 180.0; }

CameraIntrinsics Pinhole(double focal) {
  CameraIntrinsics c;
  c.width = 6000;
  c.height = 4000;
  c.focal_px = focal;
  c.cx = 3000;
  c.cy = 2000;
  return c;
}

CameraPose Pose(double heading, MountAngles mount, double height) {
  return RigCameraPose(WorldFromPlatform(heading, 0, 0),
                       Eigen::Vector3d(0, 0, height),
                       PlatformFromCamera(mount.yaw, mount.pitch, mount.roll),
                       Eigen::Vector3d::Zero());
}

Footprint Compute(const CameraIntrinsics& c, const CameraPose& pose,
                  double ground_z = 0.0) {
  FootprintOptions options;
  return ComputeFootprint(pose, BorderRays(c, options.samples_per_edge),
                          c.HasDistortion(), ground_z, options);
}

TEST(Footprint, NadirRectangle) {
  const Footprint f = Compute(Pinhole(1000), Pose(0, {}, 100));
  ASSERT_TRUE(f.valid);
  EXPECT_FALSE(f.clipped);
  // Half extents: 3000 px * 100 m / 1000 px east-west, 2000 px north-south.
  const Box2 box = f.polygon.Envelope();
  EXPECT_NEAR(box.min.x(), -300, 1e-9);
  EXPECT_NEAR(box.max.x(), 300, 1e-9);
  EXPECT_NEAR(box.min.y(), -200, 1e-9);
  EXPECT_NEAR(box.max.y(), 200, 1e-9);
  EXPECT_NEAR(f.Area(), 600.0 * 400.0, 1e-6);
  EXPECT_NEAR(f.center.norm(), 0.0, 1e-9);
  EXPECT_NEAR(f.axis_point.norm(), 0.0, 1e-9);
}

TEST(Footprint, NadirOnRaisedGround) {
  // Camera at 150 m over ground at 50 m: 100 m above it.
  const Footprint f = Compute(Pinhole(1000), Pose(90, {}, 150), 50.0);
  // Heading 90: image width along north-south now.
  EXPECT_NEAR(f.polygon.Envelope().Height(), 600.0, 1e-9);
  EXPECT_NEAR(f.polygon.Envelope().Width(), 400.0, 1e-9);
}

TEST(Footprint, ForwardObliqueTrapezoid) {
  // Vertical half field of view 20 deg, axis 45 deg forward, 100 m up.
  const double v = std::tan(Deg(20));
  const double focal = 2000.0 / v;
  const double u = 3000.0 / focal;
  const Footprint f = Compute(Pinhole(focal), Pose(0, {0, 45, 0}, 100));
  ASSERT_TRUE(f.valid);
  ASSERT_EQ(f.polygon.vertices.size(), 4u);
  // Ground ray of camera (u, v, 1): world (u, k(1 - v), -k(1 + v)), k =
  // 1/sqrt2.
  const double k = std::sqrt(0.5);
  const double y_near = 100 * std::tan(Deg(25));  // image bottom row
  const double y_far = 100 * std::tan(Deg(65));   // image top row
  const double half_near = u * 100 / (k * (1 + v));
  const double half_far = u * 100 / (k * (1 - v));
  const Box2 box = f.polygon.Envelope();
  EXPECT_NEAR(box.min.y(), y_near, 1e-9);
  EXPECT_NEAR(box.max.y(), y_far, 1e-9);
  EXPECT_NEAR(box.max.x(), half_far, 1e-9);
  const double depth = y_far - y_near;
  EXPECT_NEAR(f.Area(), (half_near + half_far) * depth, 1e-6);
  // Trapezoid centroid: from the near side, h (b1 + 2 b2) / (3 (b1 + b2)).
  const double y_centroid = y_near + depth * (half_near + 2 * half_far) /
                                         (3 * (half_near + half_far));
  EXPECT_NEAR(f.center.y(), y_centroid, 1e-9);
  EXPECT_NEAR(f.center.x(), 0.0, 1e-9);
  EXPECT_NEAR(f.axis_point.y(), 100.0, 1e-9);
}

TEST(Footprint, RaysAboveTheHorizonAreClipped) {
  // Axis 80 deg forward with a 20 deg half field: the top edge looks 10 deg
  // above the horizon.
  const double focal = 2000.0 / std::tan(Deg(20));
  const Footprint f = Compute(Pinhole(focal), Pose(0, {0, 80, 0}, 100));
  ASSERT_TRUE(f.valid);
  EXPECT_TRUE(f.clipped);
  const double max_range = FootprintOptions().max_range_factor * 100;
  for (const auto& p : f.polygon.vertices) {
    EXPECT_LE(p.norm(), max_range * (1 + 1e-9));
  }
  double farthest = 0;
  for (const auto& p : f.polygon.vertices)
    farthest = std::max(farthest, p.norm());
  EXPECT_NEAR(farthest, max_range, 1e-6);
  // Near edge at 100 tan(60) is unaffected.
  EXPECT_NEAR(f.polygon.Envelope().min.y(), 100 * std::tan(Deg(60)), 1e-6);
}

TEST(Footprint, CameraLookingUpOrUnderground) {
  const double focal = 1000;
  // Mount pitch 90 and platform pitch 60: the axis points 60 deg above the
  // horizon; the footprint stays finite.
  const CameraPose up =
      RigCameraPose(WorldFromPlatform(0, 60, 0), Eigen::Vector3d(0, 0, 100),
                    PlatformFromCamera(0, 90, 0), Eigen::Vector3d::Zero());
  const Footprint f = Compute(Pinhole(focal), up);
  EXPECT_TRUE(f.clipped);
  for (const auto& p : f.polygon.vertices) EXPECT_LE(p.norm(), 1000 + 1e-6);
  // Below the ground plane: no footprint.
  EXPECT_FALSE(Compute(Pinhole(focal), Pose(0, {}, 100), 120.0).valid);
  EXPECT_FALSE(Compute(Pinhole(focal), Pose(0, {}, 100), 100.0).valid);
}

class DistortedFootprint : public ::testing::TestWithParam<double> {};

// With k1 > 0 the undistorted border bulges outward, so border samples are
// hull vertices; with k1 < 0 it caves in and the corners span the hull.
TEST_P(DistortedFootprint, VerticesProjectBackOntoTheImageBorder) {
  CameraIntrinsics c = Pinhole(3500);
  c.k1 = GetParam();
  c.k2 = 0.02;
  c.p1 = 0.001;
  const CameraPose pose = Pose(30, {0, 45, 0}, 120);
  const Footprint f = Compute(c, pose);
  ASSERT_TRUE(f.valid);
  if (c.k1 > 0) {
    ASSERT_GT(f.polygon.vertices.size(), 4u);
  }
  // OpenCV projects the footprint vertices (ground, z = 0) back to pixels:
  // each must lie on the image border.
  std::vector<cv::Point3d> world;
  for (const auto& p : f.polygon.vertices) world.emplace_back(p.x(), p.y(), 0);
  cv::Mat r(3, 3, CV_64F), rvec;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.at<double>(i, j) = pose.cam_from_world(i, j);
  cv::Rodrigues(r, rvec);
  const Eigen::Vector3d t = pose.Translation();
  const cv::Mat camera = (cv::Mat_<double>(3, 3) << c.focal_px, 0, c.cx, 0,
                          c.focal_px, c.cy, 0, 0, 1);
  const cv::Mat dist = (cv::Mat_<double>(1, 5) << c.k1, c.k2, c.p1, c.p2, c.k3);
  std::vector<cv::Point2d> pixels;
  cv::projectPoints(world, rvec, cv::Vec3d(t.x(), t.y(), t.z()), camera, dist,
                    pixels);
  for (const auto& px : pixels) {
    const double to_border = std::min({std::abs(px.x), std::abs(px.x - 6000),
                                       std::abs(px.y), std::abs(px.y - 4000)});
    EXPECT_LT(to_border, 1e-5) << px;
  }
}

INSTANTIATE_TEST_SUITE_P(Footprint, DistortedFootprint,
                         ::testing::Values(0.1, -0.15));

}  // namespace
}  // namespace obsfm
