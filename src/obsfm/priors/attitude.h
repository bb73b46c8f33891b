#pragma once

#include <Eigen/Core>

// Attitude conventions of docs/interfaces.md, in one place. Frames:
//  - world: local east-north-up (ENU), metres;
//  - platform (body): x toward the nose, y toward the right wing, z down;
//  - camera: COLMAP/OpenCV, x to the image right, y to the image bottom,
//    z along the optical axis.
// All angles in degrees.
namespace obsfm {

// Aircraft attitude in NED: yaw = heading clockwise from north, pitch = nose
// up positive, roll = right wing down positive, applied yaw, pitch, roll
// (intrinsic z-y'-x''), i.e. ned_from_platform = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d WorldFromPlatform(double yaw, double pitch, double roll);

// Rig mount of a camera relative to the reference camera that looks straight
// down with its image top toward the nose. pitch tilts the optical axis
// toward the nose, roll toward the right wing, yaw turns the camera about the
// platform's vertical axis (clockwise seen from above, like a heading);
// applied yaw, then pitch, then roll:
//   platform_from_camera = Rz(yaw) Ry(pitch) Rx(-roll) * platform_from_nadir.
// Rx(-roll): the aircraft's roll (right wing down) tilts a down-looking axis
// to the left, while the spec's mount roll tilts it to the right.
Eigen::Matrix3d PlatformFromCamera(double mount_yaw, double mount_pitch,
                                   double mount_roll);

// The reference (nadir) camera in the platform frame: image right = right
// wing, image top = nose, optical axis = down.
Eigen::Matrix3d PlatformFromNadirCamera();

// Photogrammetric omega/phi/kappa of a camera (Pix4D and classic
// photogrammetry): R = Rx(omega) Ry(phi) Rz(kappa) turns the photogrammetric
// camera frame (x right, y up, z toward the viewer, looking along -z) into
// the world frame. All zero: looking straight down, image top to the north.
Eigen::Matrix3d WorldFromCameraOpk(double omega, double phi, double kappa);

// A gimbal's absolute yaw/pitch/roll as DJI writes them in XMP
// (drone-dji:GimbalYawDegree/...): NED, aircraft convention, for a camera
// frame that looks along x (forward) with the image top up at zero angles.
// Pitch -90 looks straight down with the image top toward the yaw heading.
Eigen::Matrix3d WorldFromCameraGimbal(double yaw, double pitch, double roll);

// Heading (yaw, degrees clockwise from north) of a horizontal ENU direction.
double HeadingOfDirection(const Eigen::Vector2d& east_north);

}  // namespace obsfm
