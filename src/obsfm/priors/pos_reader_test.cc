#include "obsfm/priors/pos_reader.h"

#include <gtest/gtest.h>

#include <sstream>

#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"

namespace obsfm {
namespace {

std::vector<std::string> Lines(const std::string& text) {
  return SplitLines(text);
}

PosData Parse(const std::string& text) {
  return ParsePos(Lines(text), "pos.csv");
}

void ExpectPosError(const std::string& text, int line,
                    const std::string& fragment) {
  try {
    Parse(text);
    FAIL() << "no error for:\n" << text;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "pos.csv");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(e.message().find(fragment), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(
                  "pos.csv:" + std::to_string(line) + ": ", 0),
              0u)
        << e.what();
  }
}

TEST(PosReader, GeodeticWithPlatformAttitudeAnyOrderAnyCase) {
  const PosData pos = Parse(
      "# flight log\n"
      "Image, LON, lat, Alt, Yaw, pitch, roll, camera, sigma_xy, SIGMA_Z\n"
      "a.jpg, 114.357, 30.528, 205.5, 90.0, 1.5, -2.0, N, 1.5, 3\n"
      "\n"
      "# a comment between rows\n"
      "\"b,c.jpg\", 114.358, 30.529, 206, 270, 0, 0, F, , \n");
  EXPECT_TRUE(pos.geodetic);
  ASSERT_EQ(pos.records.size(), 2u);
  const PosRecord& a = pos.records[0];
  EXPECT_EQ(a.image, "a.jpg");
  EXPECT_EQ(a.line, 3);
  EXPECT_DOUBLE_EQ(a.position.x(), 30.528);   // lat
  EXPECT_DOUBLE_EQ(a.position.y(), 114.357);  // lon
  EXPECT_DOUBLE_EQ(a.position.z(), 205.5);
  EXPECT_EQ(a.attitude, AttitudeKind::kPlatformYpr);
  EXPECT_TRUE(a.angles.isApprox(Eigen::Vector3d(90, 1.5, -2)));
  EXPECT_EQ(a.camera, "N");
  EXPECT_DOUBLE_EQ(*a.sigma_xy, 1.5);
  EXPECT_DOUBLE_EQ(*a.sigma_z, 3.0);
  const PosRecord& b = pos.records[1];
  EXPECT_EQ(b.image, "b,c.jpg");  // a quoted comma
  EXPECT_EQ(b.line, 6);
  EXPECT_FALSE(b.sigma_xy);
  EXPECT_FALSE(b.sigma_z);
}

TEST(PosReader, LocalWithOmegaPhiKappa) {
  const PosData pos =
      Parse("image,x,y,z,omega,phi,kappa\r\nx1.tif,10,-20,150,1,2,3\r\n");
  EXPECT_FALSE(pos.geodetic);
  ASSERT_EQ(pos.records.size(), 1u);
  EXPECT_EQ(pos.records[0].attitude, AttitudeKind::kCameraOpk);
  EXPECT_TRUE(pos.records[0].position.isApprox(Eigen::Vector3d(10, -20, 150)));
  EXPECT_TRUE(pos.records[0].angles.isApprox(Eigen::Vector3d(1, 2, 3)));
}

TEST(PosReader, NoAttitude) {
  const PosData pos = Parse("image,x,y,z\na,0,0,100\nb,10,0,100\n");
  EXPECT_EQ(pos.records[1].attitude, AttitudeKind::kNone);
}

TEST(PosReader, RoundTripsThroughCsv) {
  const PosData pos = Parse(
      "image,lat,lon,alt,yaw,pitch,roll,camera,sigma_xy\n"
      "\"a,b.jpg\",30.1234567891,114.5,100.25,10,1,2,N,0.5\n"
      "c.jpg,-30.5,-114.25,99,350,-1,-2,F,\n");
  std::vector<std::string> lines = Lines(PosToCsv(pos));
  const PosData back = ParsePos(lines, "back.csv");
  ASSERT_EQ(back.records.size(), 2u);
  EXPECT_EQ(back.records[0].image, "a,b.jpg");
  EXPECT_NEAR(back.records[0].position.x(), 30.1234567891, 1e-9);
  EXPECT_NEAR(back.records[1].angles.x(), 350, 1e-9);
  EXPECT_EQ(back.records[1].camera, "F");
  EXPECT_DOUBLE_EQ(*back.records[0].sigma_xy, 0.5);
  EXPECT_FALSE(back.records[1].sigma_xy);
}

// Capture times (seconds, any origin) in a `time` column, optional per row,
// written back with microseconds.
TEST(PosReader, CaptureTimes) {
  const PosData pos = Parse(
      "image,x,y,z,time\n"
      "a.jpg,0,0,100,1466699519.25\n"
      "b.jpg,12,0,100,\n");
  ASSERT_EQ(pos.records.size(), 2u);
  EXPECT_DOUBLE_EQ(*pos.records[0].time_s, 1466699519.25);
  EXPECT_FALSE(pos.records[1].time_s);
  const PosData back = ParsePos(Lines(PosToCsv(pos)), "back.csv");
  EXPECT_NEAR(*back.records[0].time_s, 1466699519.25, 1e-6);
  EXPECT_FALSE(back.records[1].time_s);
  ExpectPosError("image,x,y,z,time\na.jpg,0,0,100,noon\n", 2,
                 "column \"time\": \"noon\" is not a finite number");
  ExpectPosError("image,x,y,z,time\na.jpg,0,0,100,inf\n", 2,
                 "is not a finite number");
}

TEST(PosReader, BadInputNamesFileAndLine) {
  ExpectPosError("image,lat,lon,alt\na.jpg,30,114\n", 2,
                 "expected 4 columns as in the header (line 1), found 3");
  ExpectPosError("image,lat,lon,alt\na.jpg,30,114,100,7\n", 2, "found 5");
  ExpectPosError("image,lat,lon,alt\n\na.jpg,abc,114,100\n", 3,
                 "column \"lat\": \"abc\" is not a finite number");
  ExpectPosError("image,lat,lon,alt\na.jpg,30,NaN,100\n", 2,
                 "column \"lon\": \"NaN\" is not a finite number");
  ExpectPosError("image,lat,lon,alt\na.jpg,30,114,inf\n", 2, "\"alt\"");
  ExpectPosError("image,lat,lon,alt\na.jpg,91,114,100\n", 2,
                 "latitude 91 is out of range");
  ExpectPosError("image,lat,lon,alt\na.jpg,-45,-180.5,100\n", 2,
                 "longitude -180.5 is out of range");
  ExpectPosError("image,x,y,z\na.jpg,1,2,3\nb.jpg,1,2,3\na.jpg,4,5,6\n", 4,
                 "duplicate image \"a.jpg\" (first on line 2)");
  ExpectPosError("# only a comment\n\nimage,lat,lon\n", 3,
                 "position column \"alt\" is missing");
  ExpectPosError("name,x,y,z\n", 1, "missing required column \"image\"");
  ExpectPosError("image,x,y,z\n\"a b.jpg\",1,2,3\n", 2,
                 "\"a b.jpg\": the image name has a space");
  ExpectPosError("image,x,y,z,yaw,pitch,roll\na.jpg,1,2,3,1e308,0,0\n", 2,
                 "yaw 1e+308 is out of range [-360, 360] deg");
  ExpectPosError("image,x,y\n", 1, "position column \"z\" is missing");
  ExpectPosError("image,lat,lon,alt,x,y,z\n", 1, "not both");
  ExpectPosError("image,x,y,z,yaw,pitch\n", 1, "attitude column \"roll\"");
  ExpectPosError("image,x,y,z,yaw,pitch,roll,omega,phi,kappa\n", 1, "not both");
  ExpectPosError("image,x,y,Z,z\n", 1, "duplicate column \"z\"");
  ExpectPosError("image,x,y,z\n", 1, "no image rows");
  ExpectPosError("image,x,y,z\n,1,2,3\n", 2, "empty image name");
  ExpectPosError("image,x,y,z,sigma_xy\na,1,2,3,-1\n", 2, "must be > 0");
  ExpectPosError("image,x,y,z,yaw,pitch,roll\na,1,2,3,0,95,0\n", 2,
                 "pitch 95 is out of range");
  ExpectPosError("image,x,y,z\n\"a,1,2,3\n", 2, "unterminated quote");
}

TEST(PosReader, EmptyAndMissingFiles) {
  try {
    ParsePos({}, "empty.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("no header row"), std::string::npos);
  }
  EXPECT_THROW(ReadPosFile("/nonexistent.csv"), InputError);
}

}  // namespace
}  // namespace obsfm
