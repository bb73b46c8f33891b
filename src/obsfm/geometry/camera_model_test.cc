#include "obsfm/geometry/camera_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>

namespace obsfm {
namespace {

CameraIntrinsics DistortedCamera() {
  CameraIntrinsics cam;
  cam.width = 6000;
  cam.height = 4000;
  cam.focal_px = 3500.0;
  cam.cx = 3010.0;
  cam.cy = 1985.0;
  cam.k1 = -0.12;
  cam.k2 = 0.08;
  cam.k3 = -0.01;
  cam.p1 = 0.0007;
  cam.p2 = -0.0004;
  return cam;
}

cv::Mat CameraMatrix(const CameraIntrinsics& c) {
  return (cv::Mat_<double>(3, 3) << c.focal_px, 0, c.cx, 0, c.focal_px, c.cy, 0,
          0, 1);
}

cv::Mat DistCoeffs(const CameraIntrinsics& c) {
  return (cv::Mat_<double>(1, 5) << c.k1, c.k2, c.p1, c.p2, c.k3);
}

TEST(CameraIntrinsics, ProjectionMatchesOpenCv) {
  const CameraIntrinsics cam = DistortedCamera();
  std::vector<cv::Point3d> points = {
      {0.3, -0.2, 1.0}, {-0.8, 0.55, 1.0}, {0.0, 0.0, 2.0}, {1.2, 0.7, 1.5}};
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                    CameraMatrix(cam), DistCoeffs(cam), expected);
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d px =
        cam.ProjectToPixel({points[i].x, points[i].y, points[i].z});
    EXPECT_NEAR(px.x(), expected[i].x, 1e-8);
    EXPECT_NEAR(px.y(), expected[i].y, 1e-8);
  }
}

TEST(CameraIntrinsics, PixelToRayMatchesOpenCvUndistortion) {
  const CameraIntrinsics cam = DistortedCamera();
  // Image corners and border points, where undistortion is hardest.
  std::vector<cv::Point2d> pixels = {{0, 0},       {6000, 0},   {6000, 4000},
                                     {0, 4000},    {3000, 0},   {0, 2000},
                                     {1234, 3456}, {3010, 1985}};
  std::vector<cv::Point2d> expected;
  cv::undistortPoints(pixels, expected, CameraMatrix(cam), DistCoeffs(cam),
                      cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT, 200, 0));
  for (size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector3d ray = cam.PixelToRay({pixels[i].x, pixels[i].y});
    EXPECT_NEAR(ray.x(), expected[i].x, 1e-6) << i;
    EXPECT_NEAR(ray.y(), expected[i].y, 1e-6) << i;
    // And the round trip is exact.
    const Eigen::Vector2d back = cam.ProjectToPixel(ray);
    EXPECT_NEAR(back.x(), pixels[i].x, 1e-6);
    EXPECT_NEAR(back.y(), pixels[i].y, 1e-6);
  }
}

TEST(CameraIntrinsics, PinholeRays) {
  CameraIntrinsics cam;
  cam.width = 100;
  cam.height = 80;
  cam.focal_px = 50;
  cam.cx = 50;
  cam.cy = 40;
  const Eigen::Vector3d ray = cam.PixelToRay({100, 0});
  EXPECT_DOUBLE_EQ(ray.x(), 1.0);
  EXPECT_DOUBLE_EQ(ray.y(), -0.8);
  EXPECT_FALSE(cam.HasDistortion());
}

// Hand-computed: (1, 0.5, 2) projects to (50 + 25, 40 + 12.5) px; an
// observation at (78, 56.5) is 3 and 4 px off. At or behind the camera
// there is no projection.
TEST(CameraIntrinsics, PixelErrorIsTheDistanceToTheProjection) {
  CameraIntrinsics cam;
  cam.focal_px = 50;
  cam.cx = 50;
  cam.cy = 40;
  EXPECT_NEAR(cam.PixelError({1, 0.5, 2}, {78, 56.5}), 5.0, 1e-12);
  EXPECT_TRUE(std::isinf(cam.PixelError({1, 0.5, 0}, {75, 52.5})));
  EXPECT_TRUE(std::isinf(cam.PixelError({1, 0.5, -2}, {75, 52.5})));
}

// Hand-computed: 1000 x 750 at f 800 centred reaches 625 px = 0.78125; with
// cx 300 the farthest corner is (700, 375) away: 794.1 px = 0.99265.
TEST(CameraIntrinsics, CornerRadiusIsTheFarthestCornerOverTheFocal) {
  CameraIntrinsics k;
  k.width = 1000;
  k.height = 750;
  k.focal_px = 800;
  k.cx = 500;
  k.cy = 375;
  EXPECT_DOUBLE_EQ(k.CornerRadius(), 0.78125);
  k.cx = 300;
  EXPECT_NEAR(k.CornerRadius(), std::hypot(700.0, 375.0) / 800, 1e-15);
  EXPECT_NEAR(k.CornerRadius(), 0.99265, 1e-5);
}

}  // namespace
}  // namespace obsfm
