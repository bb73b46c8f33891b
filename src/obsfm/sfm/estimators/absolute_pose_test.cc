#include "obsfm/sfm/estimators/absolute_pose.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace obsfm {
namespace {

constexpr double kDeg = M_PI / 180.0;

// A camera 100 m above 60 points on a 200 x 200 m patch with 20 m of
// relief; pixels at 0.5 px noise, the last `wrong` of them replaced by
// random pixels.
struct Case {
  CameraIntrinsics camera;
  Rigid3d truth;
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> points;
};

Case MakeCase(size_t wrong) {
  Case c;
  c.camera.width = 1000, c.camera.height = 750;
  c.camera.focal_px = 800, c.camera.cx = 500, c.camera.cy = 375;
  c.camera.k1 = -0.05;
  c.truth.rotation = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                     Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
  c.truth.translation = -(c.truth.rotation * Eigen::Vector3d(10, -5, 100));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 0.5);
  while (c.points.size() < 60) {
    const Eigen::Vector3d x(10 + 100 * u(rng), -5 + 100 * u(rng),
                            10 + 10 * u(rng));
    const Eigen::Vector2d p = c.camera.ProjectToPixel(c.truth * x);
    if (p.x() < 0 || p.y() < 0 || p.x() > 1000 || p.y() > 750) continue;
    c.points.push_back(x);
    c.pixels.push_back(p + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  for (size_t i = c.points.size() - wrong; i < c.points.size(); ++i) {
    c.pixels[i] = Eigen::Vector2d(500 + 500 * u(rng), 375 + 375 * u(rng));
  }
  return c;
}

double CenterError(const Rigid3d& a, const Rigid3d& b) {
  return (a.Inverse().translation - b.Inverse().translation).norm();
}

TEST(AbsolutePose, RansacFindsThePoseAmongWrongCorrespondences) {
  const Case c = MakeCase(20);
  size_t inliers = 0;
  const auto pose =
      EstimateAbsolutePose(c.camera, c.pixels, c.points, 4.0, 30, &inliers);
  ASSERT_TRUE(pose);
  EXPECT_GE(inliers, 40u);
  EXPECT_LE(inliers, 42u);  // a random pixel may land near its point
  EXPECT_LT(CenterError(*pose, c.truth), 0.3);
  EXPECT_LT(pose->rotation.angularDistance(c.truth.rotation), 0.3 * kDeg);
}

// From a start as far off as GNSS and attitude priors leave a pose (4 m,
// 3 deg), the refinement reaches the pose RANSAC finds; with every
// correspondence wrong it finds no pose.
TEST(AbsolutePose, RefinementFromAPriorPose) {
  const Case c = MakeCase(20);
  Rigid3d start;
  start.rotation =
      Eigen::AngleAxisd(3 * kDeg, Eigen::Vector3d(1, 1, 0).normalized()) *
      c.truth.rotation;
  start.translation = -(start.rotation * (c.truth.Inverse().translation +
                                          Eigen::Vector3d(3, -2, 2)));
  size_t inliers = 0;
  const auto pose = RefineAbsolutePoseFrom(c.camera, c.pixels, c.points, start,
                                           4.0, 30, &inliers);
  ASSERT_TRUE(pose);
  EXPECT_GE(inliers, 40u);
  EXPECT_LE(inliers, 42u);
  EXPECT_LT(CenterError(*pose, c.truth), 0.3);
  EXPECT_LT(pose->rotation.angularDistance(c.truth.rotation), 0.3 * kDeg);

  const Case wrong = MakeCase(60);
  EXPECT_FALSE(RefineAbsolutePoseFrom(wrong.camera, wrong.pixels, wrong.points,
                                      start, 4.0, 30, &inliers));
  EXPECT_LT(inliers, 30u);
}

}  // namespace
}  // namespace obsfm
