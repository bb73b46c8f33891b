#include "obsfm/geometry/rotation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace obsfm {
namespace {

TEST(Rotation, AxisRotationsAreCounterClockwise) {
  const double q = DegToRad(90.0);
  EXPECT_TRUE(
      (RotZ(q) * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_TRUE(
      (RotX(q) * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(
      (RotY(q) * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX()));
}

TEST(Rotation, MatchesEigenAngleAxis) {
  const double a = 0.37;
  EXPECT_TRUE(RotX(a).isApprox(
      Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix()));
  EXPECT_TRUE(RotY(a).isApprox(
      Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix()));
  EXPECT_TRUE(RotZ(a).isApprox(
      Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix()));
}

TEST(Rotation, AngleBetweenRotations) {
  EXPECT_NEAR(RotationAngleDeg(RotZ(DegToRad(10)), RotZ(DegToRad(35))), 25.0,
              1e-9);
  EXPECT_NEAR(RotationAngleDeg(RotX(0.2), RotX(0.2)), 0.0, 1e-6);
}

}  // namespace
}  // namespace obsfm
