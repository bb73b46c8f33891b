#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <vector>

namespace obsfm {

// A feature frame as COLMAP stores it: position (COLMAP pixel convention,
// origin at the top-left corner of the top-left pixel) and the affine shape
// [a11 a12; a21 a22] that maps the unit circle onto the feature's region.
// For SIFT: a = scale * [cos o, -sin o; sin o, cos o].
struct FeatureKeypoint {
  float x = 0, y = 0;
  float a11 = 1, a12 = 0, a21 = 0, a22 = 1;

  static FeatureKeypoint FromScaleOrientation(float x, float y, float scale,
                                              float orientation) {
    const float c = std::cos(orientation), s = std::sin(orientation);
    return {x, y, scale * c, -scale * s, scale * s, scale * c};
  }
  float Scale() const {
    return 0.5f * (std::hypot(a11, a21) + std::hypot(a12, a22));
  }
  float Orientation() const { return std::atan2(a21, a11); }
};

using FeatureKeypoints = std::vector<FeatureKeypoint>;
// One 128-byte SIFT descriptor per row (COLMAP's uint8 normalisation).
using FeatureDescriptors =
    Eigen::Matrix<uint8_t, Eigen::Dynamic, 128, Eigen::RowMajor>;

// Indices of two matched features.
struct FeatureMatch {
  uint32_t idx1 = 0, idx2 = 0;
  bool operator==(const FeatureMatch&) const = default;
};
using FeatureMatches = std::vector<FeatureMatch>;

}  // namespace obsfm
