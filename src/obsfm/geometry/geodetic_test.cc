#include "obsfm/geometry/geodetic.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace obsfm {
namespace {

constexpr double kA = 6378137.0;            // WGS84 semi-major axis
constexpr double kF = 1.0 / 298.257223563;  // WGS84 flattening
constexpr double kE2 = kF * (2.0 - kF);     // first eccentricity squared
constexpr double kRad = std::numbers::pi / 180.0;

TEST(LocalEnuFrame, SmallOffsetsFollowTheEllipsoidRadii) {
  const double lat0 = 46.8426, lon0 = -91.994;
  LocalEnuFrame frame(lat0, lon0);
  const double s = std::sin(lat0 * kRad);
  const double w = 1.0 - kE2 * s * s;
  const double meridian_radius = kA * (1.0 - kE2) / std::pow(w, 1.5);
  const double normal_radius = kA / std::sqrt(w);

  const double d = 1e-4;  // degrees, about 11 m
  const Eigen::Vector3d north = frame.ToEnu(lat0 + d, lon0, 0.0);
  EXPECT_NEAR(north.y(), meridian_radius * d * kRad, 1e-3);
  EXPECT_NEAR(north.x(), 0.0, 1e-6);

  const Eigen::Vector3d east = frame.ToEnu(lat0, lon0 + d, 0.0);
  EXPECT_NEAR(east.x(), normal_radius * std::cos(lat0 * kRad) * d * kRad, 1e-3);
  EXPECT_NEAR(east.y(), 0.0, 1e-3);

  // Origin height 0: a height maps to z, less the drop of the curvature.
  const Eigen::Vector3d up = frame.ToEnu(lat0, lon0, 198.3);
  EXPECT_NEAR(up.z(), 198.3, 1e-6);
}

TEST(LocalEnuFrame, RoundTrip) {
  LocalEnuFrame frame(30.5, 114.3);
  const Eigen::Vector3d enu(1234.5, -987.6, 175.0);
  const Eigen::Vector3d geo = frame.ToGeodetic(enu);
  EXPECT_TRUE(frame.ToEnu(geo.x(), geo.y(), geo.z()).isApprox(enu, 1e-12));
}

}  // namespace
}  // namespace obsfm
