#include "obsfm/priors/gcp_positions.h"

#include <gtest/gtest.h>

#include "obsfm/util/error.h"

namespace obsfm {
namespace {

// A file in WGS84 (x longitude, y latitude, as ODM writes it), one
// observation a line from line 2.
GcpFile Wgs84File(
    const std::vector<std::pair<std::string, Eigen::Vector3d>>& gcps) {
  GcpFile file;
  file.path = "gcp_list.txt";
  file.crs = "EPSG:4326";
  for (const auto& [name, geo] : gcps) {
    GcpObservation o;
    o.geo = geo;
    o.gcp = name;
    o.image = "a.jpg";
    o.line = int(file.observations.size()) + 2;
    file.observations.push_back(o);
  }
  return file;
}

std::string ErrorOf(const GcpFile& file,
                    const std::optional<Eigen::Vector2d>& gnss_origin) {
  Eigen::Vector2d origin;
  try {
    GcpPositionsInFrame(file, gnss_origin, &origin);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// On the equator a degree of longitude is a * pi / 180 = 111 319.5 m and a
// degree of latitude M * pi / 180 with M = a (1 - e^2) = 6 335 439 m:
// 110 574.4 m (WGS84 a = 6 378 137 m, e^2 = 0.00669438).
TEST(GcpPositions, AreMetresEastNorthUpAboutTheirMean) {
  const GcpFile file = Wgs84File({{"w", {-0.01, 0, 0}},
                                  {"e", {0.01, 0, 0}},
                                  {"n", {0, 0.01, 50}},
                                  {"s", {0, -0.01, 0}}});
  Eigen::Vector2d origin;
  const std::vector<Eigen::Vector3d> enu =
      GcpPositionsInFrame(file, std::nullopt, &origin);
  EXPECT_NEAR(origin.x(), 0, 1e-12);
  EXPECT_NEAR(origin.y(), 0, 1e-12);
  ASSERT_EQ(enu.size(), 4u);
  EXPECT_NEAR(enu[0].x(), -1113.195, 0.01);
  EXPECT_NEAR(enu[1].x(), 1113.195, 0.01);
  EXPECT_NEAR(enu[2].y(), 1105.744, 0.01);
  // 50 m up less the Earth's curve over 1.1 km: d^2 / 2R = 0.1 m.
  EXPECT_NEAR(enu[2].z(), 49.9, 0.05);
  EXPECT_NEAR(enu[3].y(), -1105.744, 0.01);
}

TEST(GcpPositions, AGnssOriginIsTheFrameAndFarPointsAreRefusedIn3D) {
  // 0.4 degrees east of the origin at 1 km height: east is
  // (a + h) sin(0.4 deg) = 6 379 137 m * 0.00698126 = 44 534.4 m.
  const GcpFile near = Wgs84File({{"g", {0.4, 0, 1000}}});
  Eigen::Vector2d origin;
  const std::vector<Eigen::Vector3d> enu =
      GcpPositionsInFrame(near, Eigen::Vector2d(0, 0), &origin);
  EXPECT_NEAR(enu[0].x(), 44534.4, 0.1);
  // 25 km up as well: sqrt(44.5^2 + 25^2) km = 51 km (less the curve).
  const std::string far =
      ErrorOf(Wgs84File({{"g", {0.4, 0, 25000}}}), Eigen::Vector2d(0, 0));
  EXPECT_NE(far.find("gcp_list.txt:2: "), std::string::npos) << far;
  EXPECT_NE(far.find("lies 51 km from the images' GNSS positions"),
            std::string::npos)
      << far;
  // Without GNSS there is no frame to be far from.
  EXPECT_EQ(ErrorOf(Wgs84File({{"g", {0.4, 0, 25000}}}), std::nullopt), "");
}

TEST(GcpPositions, PositionsNoGroundCanHaveAreRefusedByLine) {
  const std::string high = ErrorOf(
      Wgs84File({{"a", {0, 0, 0}}, {"b", {0.001, 0, 1e6}}}), std::nullopt);
  EXPECT_NE(high.find("gcp_list.txt:3: "), std::string::npos) << high;
  EXPECT_NE(high.find("has a height of 1e+06 m"), std::string::npos) << high;
  const std::string deep =
      ErrorOf(Wgs84File({{"a", {0, 0, -1500}}}), std::nullopt);
  EXPECT_NE(deep.find("has a height of -1500 m"), std::string::npos) << deep;
  // Latitude 120: x and y swapped in a file of another region.
  const std::string swapped =
      ErrorOf(Wgs84File({{"a", {47, 120, 400}}}), std::nullopt);
  EXPECT_NE(swapped.find("is no position on the Earth"), std::string::npos)
      << swapped;
}

TEST(GcpPositions, TwoGcpsInOnePlaceAreRefusedNamingBothLines) {
  const std::string shared = ErrorOf(Wgs84File({{"p1", {0.001, 0.002, 10}},
                                                {"p2", {0.003, 0.002, 10}},
                                                {"p3", {0.001, 0.002, 10}}}),
                                     std::nullopt);
  EXPECT_NE(shared.find("gcp_list.txt:4: GCP 'p3' is given the position of "
                        "GCP 'p1' (line 2)"),
            std::string::npos)
      << shared;
  // One GCP seen in two images is one point, not two.
  EXPECT_EQ(ErrorOf(Wgs84File({{"p1", {0.001, 0.002, 10}},
                               {"p1", {0.001, 0.002, 10}},
                               {"p2", {0.003, 0.002, 10}}}),
                    std::nullopt),
            "");
}

}  // namespace
}  // namespace obsfm
