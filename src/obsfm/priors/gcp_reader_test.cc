#include "obsfm/priors/gcp_reader.h"

#include <gtest/gtest.h>

#include <GeographicLib/UTMUPS.hpp>
#include <fstream>

#include "obsfm/testing/test_dir.h"
#include "obsfm/util/error.h"

namespace obsfm {
namespace {

std::string Write(const ScopedTestDir& dir, const std::string& text) {
  const std::string path = (dir / "gcp_list.txt").string();
  std::ofstream(path) << text;
  return path;
}

std::string ErrorOf(const std::string& path) {
  try {
    ReadGcpFile(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(GcpReader, ReadsOdmLinesWithRoles) {
  ScopedTestDir dir;
  const GcpFile f = ReadGcpFile(Write(dir,
                                      "WGS84 UTM 31N\n"
                                      "# a comment\n"
                                      "699310.1 5632000.5 12.3 100.5 200.25 "
                                      "DJI_0018.JPG gcp1\n"
                                      "699310.1 5632000.5 12.3 300 20 "
                                      "DJI_0019.JPG gcp1 control\n"
                                      "699400 5632100 10 50 60 DJI_0019.JPG "
                                      "chk1 check  # trailing comment\n"));
  EXPECT_EQ(ProjDefinitionOf(f.crs),
            "+proj=utm +zone=31 +datum=WGS84 +units=m +no_defs");
  ASSERT_EQ(f.observations.size(), 3u);
  EXPECT_EQ(f.observations[0].gcp, "gcp1");
  EXPECT_EQ(f.observations[0].role, GcpRole::kControl);
  EXPECT_EQ(f.observations[0].pixel, Eigen::Vector2d(100.5, 200.25));
  EXPECT_EQ(f.observations[2].role, GcpRole::kCheck);
  EXPECT_EQ(f.observations[2].line, 5);
  EXPECT_EQ(ProjDefinitionOf("WGS84"), "EPSG:4326");
  EXPECT_EQ(ProjDefinitionOf("WGS84 UTM 56S"),
            "+proj=utm +zone=56 +south +datum=WGS84 +units=m +no_defs");
}

TEST(GcpReader, BadLinesNameFileAndLine) {
  ScopedTestDir dir;
  EXPECT_NE(ErrorOf(Write(dir, "EPSG:32631\n1 2 3 4 5 a.jpg\n"))
                .find("gcp_list.txt:2:"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Write(dir, "EPSG:32631\n1 2 x 4 5 a.jpg g\n"))
                .find("gcp_list.txt:2: 'x' is not a number"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Write(dir, "EPSG:32631\n1 2 3 4 5 a.jpg g maybe\n"))
                .find("gcp_list.txt:2: role 'maybe'"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf(Write(dir, "EPSG:32631\n1 2 3 4 5 a.jpg g\n1 2 4 4 5 b.jpg g\n"))
          .find("gcp_list.txt:3: GCP 'g' has other coordinates than on "
                "line 2"),
      std::string::npos);
  EXPECT_NE(ErrorOf(Write(dir, "EPSG:32631\n")).find("no GCP observations"),
            std::string::npos);
}

// PROJ against GeographicLib's UTM (an independent implementation).
TEST(GcpReader, ProjectedCoordinatesToWgs84) {
  const double lat = 50.8201, lon = -0.1372;  // Brighton, UTM zone 30
  int zone;
  bool north;
  double x, y;
  GeographicLib::UTMUPS::Forward(lat, lon, zone, north, x, y);
  ASSERT_EQ(zone, 30);
  for (const std::string crs : {"EPSG:32630", "WGS84 UTM 30N"}) {
    const auto out = CrsToWgs84(crs, {{x, y, 42.0}}, "test");
    ASSERT_EQ(out.size(), 1u);
    EXPECT_NEAR(out[0].x(), lat, 1e-8) << crs;
    EXPECT_NEAR(out[0].y(), lon, 1e-8) << crs;
    EXPECT_EQ(out[0].z(), 42.0);
  }
  const auto back = Wgs84ToCrs("EPSG:32630", {{lat, lon, 42.0}}, "test");
  EXPECT_NEAR(back[0].x(), x, 1e-6);
  EXPECT_NEAR(back[0].y(), y, 1e-6);
  // WGS84 lines give x = longitude, y = latitude (ODM).
  const auto geo = CrsToWgs84("WGS84", {{lon, lat, 5.0}}, "test");
  EXPECT_NEAR(geo[0].x(), lat, 1e-12);
  EXPECT_NEAR(geo[0].y(), lon, 1e-12);
  EXPECT_THROW(CrsToWgs84("EPSG:999999", {{0, 0, 0}}, "f.txt:1"), InputError);
}

}  // namespace
}  // namespace obsfm
