#include "obsfm/priors/attitude.h"

#include <gtest/gtest.h>

#include <cmath>

namespace obsfm {
namespace {

const double kS45 = std::sqrt(0.5);

void ExpectVec(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected) {
  EXPECT_NEAR((actual - expected).norm(), 0.0, 1e-12)
      << "actual " << actual.transpose() << " expected "
      << expected.transpose();
}

TEST(Attitude, LevelPlatformAxesInEnu) {
  // Heading 0: nose north, right wing east, down = -up.
  const Eigen::Matrix3d r = WorldFromPlatform(0, 0, 0);
  ExpectVec(r.col(0), {0, 1, 0});
  ExpectVec(r.col(1), {1, 0, 0});
  ExpectVec(r.col(2), {0, 0, -1});
  // Heading 90: nose east, right wing south.
  const Eigen::Matrix3d e = WorldFromPlatform(90, 0, 0);
  ExpectVec(e.col(0), {1, 0, 0});
  ExpectVec(e.col(1), {0, -1, 0});
}

TEST(Attitude, PitchUpRaisesTheNoseRollRightLowersTheRightWing) {
  const double a = 10.0 * M_PI / 180.0;
  const Eigen::Matrix3d pitched = WorldFromPlatform(0, 10, 0);
  ExpectVec(pitched.col(0), {0, std::cos(a), std::sin(a)});
  const Eigen::Matrix3d rolled = WorldFromPlatform(0, 0, 10);
  ExpectVec(rolled.col(1), {std::cos(a), 0, -std::sin(a)});
}

TEST(Attitude, OpkZeroLooksDownWithTopNorth) {
  const Eigen::Matrix3d r = WorldFromCameraOpk(0, 0, 0);
  ExpectVec(r.col(0), {1, 0, 0});   // image right = east
  ExpectVec(r.col(1), {0, -1, 0});  // image down = south
  ExpectVec(r.col(2), {0, 0, -1});  // optical axis down
}

TEST(Attitude, OpkKappaTurnsTheImageCounterClockwise) {
  // Kappa 90: the photo x axis (image right) turns from east to north.
  const Eigen::Matrix3d r = WorldFromCameraOpk(0, 0, 90);
  ExpectVec(r.col(0), {0, 1, 0});
  ExpectVec(r.col(2), {0, 0, -1});
  // Omega 30: rotation about east; the axis -z tilts toward -north... i.e.
  // Rx(30) * (0, 0, -1) = (0, sin 30, -cos 30).
  const Eigen::Matrix3d o = WorldFromCameraOpk(30, 0, 0);
  ExpectVec(o.col(2), {0, 0.5, -std::sqrt(0.75)});
}

TEST(Attitude, DjiGimbalNadirAndForward) {
  // Pitch -90, yaw 45: looks down, image top toward heading 45 (north-east).
  const Eigen::Matrix3d nadir = WorldFromCameraGimbal(45, -90, 0);
  ExpectVec(nadir.col(2), {0, 0, -1});
  ExpectVec(-nadir.col(1), {kS45, kS45, 0});
  ExpectVec(nadir.col(0), {kS45, -kS45, 0});
  // Pitch 0, yaw 90: looks east, horizontal, image down = world down.
  const Eigen::Matrix3d level = WorldFromCameraGimbal(90, 0, 0);
  ExpectVec(level.col(2), {1, 0, 0});
  ExpectVec(level.col(1), {0, 0, -1});
}

TEST(Attitude, HeadingOfDirection) {
  EXPECT_NEAR(HeadingOfDirection({0, 1}), 0.0, 1e-12);
  EXPECT_NEAR(HeadingOfDirection({1, 0}), 90.0, 1e-12);
  EXPECT_NEAR(HeadingOfDirection({0, -1}), 180.0, 1e-12);
  EXPECT_NEAR(HeadingOfDirection({-1, 0}), 270.0, 1e-12);
  EXPECT_NEAR(HeadingOfDirection({1, 1}), 45.0, 1e-12);
}

}  // namespace
}  // namespace obsfm
