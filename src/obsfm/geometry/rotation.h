#pragma once

#include <Eigen/Core>

namespace obsfm {

double DegToRad(double deg);
double RadToDeg(double rad);

// Active right-handed rotations about the coordinate axes (angles in radians):
// RotX(a) * v turns v counter-clockwise about +x, seen from +x.
Eigen::Matrix3d RotX(double angle);
Eigen::Matrix3d RotY(double angle);
Eigen::Matrix3d RotZ(double angle);

// Angle in degrees between two rotations (the angle of a^T b).
double RotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace obsfm
