#pragma once

#include <array>

#include "obsfm/scene/reconstruction.h"

namespace obsfm {

// c_from_a = c_from_b * b_from_a.
inline Rigid3d Compose(const Rigid3d& c_from_b, const Rigid3d& b_from_a) {
  return {c_from_b.rotation * b_from_a.rotation,
          c_from_b * b_from_a.translation};
}

// COLMAP's seven numbers of a pose: qw qx qy qz tx ty tz.
inline std::array<double, 7> PoseNumbers(const Rigid3d& p) {
  return {p.rotation.w(),   p.rotation.x(),    p.rotation.y(),
          p.rotation.z(),   p.translation.x(), p.translation.y(),
          p.translation.z()};
}
inline Rigid3d PoseFromNumbers(const double* v) {
  return {Eigen::Quaterniond(v[0], v[1], v[2], v[3]).normalized(),
          Eigen::Vector3d(v[4], v[5], v[6])};
}

}  // namespace obsfm
