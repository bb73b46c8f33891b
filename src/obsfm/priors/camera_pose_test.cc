#include "obsfm/priors/camera_pose.h"

#include <gtest/gtest.h>

#include <cmath>

#include "obsfm/priors/attitude.h"
#include "obsfm/priors/rig.h"

namespace obsfm {
namespace {

const double kS45 = std::sqrt(0.5);
double Deg(double d) { return d * M_PI / 180.0; }

struct Axes {
  Eigen::Vector3d right, top, axis;  // image right, image top, optical axis
};

Axes CameraAxes(double heading, double pitch, double roll, MountAngles mount) {
  const CameraPose pose = RigCameraPose(
      WorldFromPlatform(heading, pitch, roll), Eigen::Vector3d(0, 0, 100),
      PlatformFromCamera(mount.yaw, mount.pitch, mount.roll),
      Eigen::Vector3d::Zero());
  const Eigen::Matrix3d w = pose.WorldFromCam();
  return {w.col(0), -w.col(1), w.col(2)};
}

void ExpectVec(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected) {
  EXPECT_NEAR((actual - expected).norm(), 0.0, 1e-12)
      << "actual " << actual.transpose() << " expected "
      << expected.transpose();
}

TEST(RigCameraPose, NadirCameraForEachHeading) {
  // Top of the image toward the nose, right of the image toward the right
  // wing, axis straight down.
  struct Case {
    double heading;
    Eigen::Vector3d top, right;
  } cases[] = {{0, {0, 1, 0}, {1, 0, 0}},
               {90, {1, 0, 0}, {0, -1, 0}},
               {180, {0, -1, 0}, {-1, 0, 0}},
               {270, {-1, 0, 0}, {0, 1, 0}}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.heading);
    const Axes a = CameraAxes(c.heading, 0, 0, {});
    ExpectVec(a.axis, {0, 0, -1});
    ExpectVec(a.top, c.top);
    ExpectVec(a.right, c.right);
  }
}

TEST(RigCameraPose, FourObliquesAt45Degrees) {
  // Heading 0 (nose north, right wing east).
  const Axes forward = CameraAxes(0, 0, 0, {0, 45, 0});
  ExpectVec(forward.axis, {0, kS45, -kS45});
  ExpectVec(forward.top, {0, kS45, kS45});
  ExpectVec(forward.right, {1, 0, 0});

  const Axes backward = CameraAxes(0, 0, 0, {0, -45, 0});
  ExpectVec(backward.axis, {0, -kS45, -kS45});
  ExpectVec(backward.right, {1, 0, 0});

  const Axes right = CameraAxes(0, 0, 0, {0, 0, 45});
  ExpectVec(right.axis, {kS45, 0, -kS45});
  ExpectVec(right.top, {0, 1, 0});
  ExpectVec(right.right, {kS45, 0, kS45});

  const Axes left = CameraAxes(0, 0, 0, {0, 0, -45});
  ExpectVec(left.axis, {-kS45, 0, -kS45});
  ExpectVec(left.top, {0, 1, 0});
}

TEST(RigCameraPose, ForwardObliqueFollowsTheHeading) {
  // Heading 90 (east): the forward camera looks east and down.
  ExpectVec(CameraAxes(90, 0, 0, {0, 45, 0}).axis, {kS45, 0, -kS45});
  // Heading 180: the right camera looks west (the right wing points west).
  ExpectVec(CameraAxes(180, 0, 0, {0, 0, 45}).axis, {-kS45, 0, -kS45});
  // Heading 270: the backward camera looks east.
  ExpectVec(CameraAxes(270, 0, 0, {0, -45, 0}).axis, {kS45, 0, -kS45});
}

TEST(RigCameraPose, PaperSite1Camera) {
  // Mount pitch 25 (toward the nose), roll -15 (toward the left wing):
  // axis in the platform frame (x nose, y right, z down) is
  // Ry(25) Rx(15) z = (sin25 cos15, -sin15, cos25 cos15).
  const Eigen::Vector3d platform_axis(std::sin(Deg(25)) * std::cos(Deg(15)),
                                      -std::sin(Deg(15)),
                                      std::cos(Deg(25)) * std::cos(Deg(15)));
  // Heading 0: ENU = (y, x, -z) of the platform vector.
  ExpectVec(CameraAxes(0, 0, 0, {0, 25, -15}).axis,
            {platform_axis.y(), platform_axis.x(), -platform_axis.z()});
  // Heading 90: nose east, right wing south.
  ExpectVec(CameraAxes(90, 0, 0, {0, 25, -15}).axis,
            {platform_axis.x(), -platform_axis.y(), -platform_axis.z()});
  // The camera's angle off the nadir at any heading is acos(cos25 cos15) =
  // acos(0.875426) = 28.9046 deg.
  for (const double heading : {0.0, 37.0, 90.0}) {
    const Eigen::Vector3d axis = CameraAxes(heading, 0, 0, {0, 25, -15}).axis;
    EXPECT_NEAR(std::acos(-axis.z()) * 180 / M_PI, 28.9046, 1e-4) << heading;
  }
}

TEST(RigCameraPose, PlatformAttitudeTiltsTheNadirCamera) {
  // Nose up: the belly, and the nadir camera, turn forward.
  ExpectVec(CameraAxes(0, 10, 0, {}).axis,
            {0, std::sin(Deg(10)), -std::cos(Deg(10))});
  // Right wing down: the nadir camera turns to the left.
  ExpectVec(CameraAxes(0, 0, 10, {}).axis,
            {-std::sin(Deg(10)), 0, -std::cos(Deg(10))});
}

TEST(RigCameraPose, MountYawTurnsTheImage) {
  // Yaw 90 about the vertical: the image top points to the right wing.
  const Axes a = CameraAxes(0, 0, 0, {90, 0, 0});
  ExpectVec(a.axis, {0, 0, -1});
  ExpectVec(a.top, {1, 0, 0});
}

TEST(RigCameraPose, LeverArmIsRotatedIntoTheWorld) {
  // Heading 90: 1 m toward the nose is 1 m east; 0.5 m down is 0.5 m down.
  const CameraPose pose =
      RigCameraPose(WorldFromPlatform(90, 0, 0), Eigen::Vector3d(10, 20, 100),
                    PlatformFromNadirCamera(), Eigen::Vector3d(1, 0, 0.5));
  ExpectVec(pose.center, {11, 20, 99.5});
  // Translation follows COLMAP: t = -R c, so R c + t = 0.
  ExpectVec(pose.cam_from_world * pose.center + pose.Translation(), {0, 0, 0});
  ExpectVec(pose.ViewingDirection(), {0, 0, -1});
}

}  // namespace
}  // namespace obsfm
