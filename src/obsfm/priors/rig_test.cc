#include "obsfm/priors/rig.h"

#include <gtest/gtest.h>

#include "obsfm/util/error.h"

namespace obsfm {
namespace {

// Expects parsing to fail with an InputError at `line` whose message holds
// `fragment`.
void ExpectRigError(const std::string& text, int line,
                    const std::string& fragment) {
  try {
    ParseRig(text, "rig.json");
    FAIL() << "no error for: " << text;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "rig.json");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(e.message().find(fragment), std::string::npos) << e.what();
  }
}

TEST(Rig, ParsesTheSpecExample) {
  const Rig rig = ParseRig(R"({
  "cameras": [
    {
      "id": "nadir",
      "width": 6000, "height": 4000,
      "focal_px": 2742.0, "cx": 3000.0, "cy": 2000.0,
      "k1": 0.01, "k2": -0.02, "k3": 0.003, "p1": 0.0004, "p2": -0.0005,
      "mount": {"pitch": 0, "roll": 0, "yaw": 0},
      "image_pattern": "*_N.jpg"
    }
  ],
  "ground_elevation": 12.5
})",
                           "rig.json");
  ASSERT_EQ(rig.cameras.size(), 1u);
  const RigCamera& c = rig.cameras[0];
  EXPECT_EQ(c.id, "nadir");
  EXPECT_EQ(c.intrinsics.width, 6000);
  EXPECT_EQ(c.intrinsics.height, 4000);
  EXPECT_DOUBLE_EQ(c.intrinsics.focal_px, 2742.0);
  EXPECT_DOUBLE_EQ(c.intrinsics.k1, 0.01);
  EXPECT_DOUBLE_EQ(c.intrinsics.k2, -0.02);
  EXPECT_DOUBLE_EQ(c.intrinsics.k3, 0.003);
  EXPECT_DOUBLE_EQ(c.intrinsics.p1, 0.0004);
  EXPECT_DOUBLE_EQ(c.intrinsics.p2, -0.0005);
  EXPECT_EQ(c.image_pattern, "*_N.jpg");
  EXPECT_DOUBLE_EQ(*rig.ground_elevation, 12.5);
  EXPECT_EQ(rig.MatchPattern("a_N.jpg"), 0);
  EXPECT_EQ(rig.MatchPattern("a_F.jpg"), -1);
}

TEST(Rig, FocalFromMillimetresAndDefaults) {
  const Rig rig = ParseRig(R"({"cameras": [
    {"id": "F", "width": 6000, "height": 4000, "focal_mm": 35,
     "sensor_mm": [23.4, 15.6], "mount": {"pitch": 45},
     "lever_arm": [0.1, 0, -0.2]},
    {"id": "N", "width": 6000, "height": 4000, "focal_mm": 16,
     "sensor_mm": [23.4, 15.6]}]})",
                           "rig.json");
  ASSERT_EQ(rig.cameras.size(), 2u);
  // 35 mm / 23.4 mm * 6000 px.
  EXPECT_NEAR(rig.cameras[0].intrinsics.focal_px, 8974.358974, 1e-5);
  EXPECT_NEAR(rig.cameras[1].intrinsics.focal_px, 4102.564103, 1e-5);
  EXPECT_DOUBLE_EQ(rig.cameras[0].intrinsics.cx, 3000.0);
  EXPECT_DOUBLE_EQ(rig.cameras[0].intrinsics.cy, 2000.0);
  EXPECT_DOUBLE_EQ(rig.cameras[0].mount.pitch, 45.0);
  EXPECT_DOUBLE_EQ(rig.cameras[0].mount.roll, 0.0);
  EXPECT_TRUE(rig.cameras[0].lever_arm.isApprox(Eigen::Vector3d(0.1, 0, -0.2)));
  EXPECT_FALSE(rig.ground_elevation);
  EXPECT_EQ(rig.FindCamera("N"), 1);
  EXPECT_EQ(rig.FindCamera("X"), -1);
}

TEST(Rig, RoundTripsThroughJson) {
  const Rig rig = ParseRig(R"({"cameras": [
    {"id": "L", "width": 640, "height": 480, "focal_px": 500, "k1": -0.1,
     "mount": {"roll": -45, "yaw": 3}, "image_pattern": "*_L.jpg"}],
    "ground_elevation": -4})",
                           "a.json");
  const Rig back = ParseRig(RigToJson(rig), "b.json");
  ASSERT_EQ(back.cameras.size(), 1u);
  EXPECT_EQ(back.cameras[0].id, "L");
  EXPECT_DOUBLE_EQ(back.cameras[0].intrinsics.focal_px, 500);
  EXPECT_DOUBLE_EQ(back.cameras[0].intrinsics.k1, -0.1);
  EXPECT_DOUBLE_EQ(back.cameras[0].mount.roll, -45);
  EXPECT_DOUBLE_EQ(back.cameras[0].mount.yaw, 3);
  EXPECT_EQ(back.cameras[0].image_pattern, "*_L.jpg");
  EXPECT_DOUBLE_EQ(*back.ground_elevation, -4);
}

TEST(Rig, BadInputNamesTheLine) {
  ExpectRigError("{\n  \"cameras\": [\n    {\"id\": \"a\",, }\n  ]\n}", 3,
                 "invalid JSON");
  ExpectRigError("{\"cameras\": []}", 1, "non-empty array");
  ExpectRigError(
      "{\n\"cameras\": [\n{\"id\": \"a\", \"width\": 10,\n"
      "\"height\": 10}\n]}",
      3, "focal_px");
  ExpectRigError(
      "{\n\"cameras\": [{\"id\": \"a\", \"width\": 10, \"height\": 10,\n"
      "  \"focal_px\": -5}]}",
      3, "must be > 0");
  ExpectRigError(
      "{\"cameras\": [\n{\"id\": \"a\", \"width\": 10.5, "
      "\"height\": 10, \"focal_px\": 5}]}",
      2, "whole number");
  ExpectRigError(
      "{\"cameras\": [\n {\"id\": \"a\", \"width\": 10, \"height\": 10, "
      "\"focal_px\": 5},\n {\"id\": \"a\", \"width\": 10, "
      "\"height\": 10, \"focal_px\": 5}]}",
      3, "duplicate camera id");
  ExpectRigError(
      "{\"cameras\": [\n{\"id\": \"a\", \"width\": 10, \"height\": 10,"
      "\n \"focal_mm\": 5}]}",
      3, "sensor_mm");
  ExpectRigError(
      "{\"cameras\": [{\"id\": \"a\", \"width\": 10, \"height\": 10,"
      " \"focal_px\": 5,\n \"k1\": \"x\"}]}",
      2, "\"k1\" must be a number");
  ExpectRigError(
      "{\"cameras\": [{\"id\": \"a\", \"width\": 10, \"height\": 10,"
      " \"focal_px\": 5,\n\n \"mount\": {\"pitch\": 120}}]}",
      3, "[-90, 90]");
  ExpectRigError("[1, 2]", 1, "JSON object");
}

TEST(Rig, ReadoutTimeInMillisecondsRoundTrips) {
  const Rig rig = ParseRig(R"({"cameras": [
    {"id": "a", "width": 640, "height": 480, "focal_px": 500,
     "readout_ms": 47.5},
    {"id": "b", "width": 640, "height": 480, "focal_px": 500}]})",
                           "a.json");
  EXPECT_DOUBLE_EQ(rig.cameras[0].readout_s, 0.0475);
  EXPECT_EQ(rig.cameras[0].readout_source, "rig");
  EXPECT_EQ(rig.cameras[1].readout_s, 0.0);
  EXPECT_EQ(rig.cameras[1].readout_source, "");
  const Rig back = ParseRig(RigToJson(rig), "b.json");
  EXPECT_DOUBLE_EQ(back.cameras[0].readout_s, 0.0475);
  EXPECT_EQ(back.cameras[1].readout_s, 0.0);
}

TEST(Rig, ReadoutOutsideZeroToOneSecondNamesTheLine) {
  const std::string head =
      "{\"cameras\": [{\"id\": \"a\", \"width\": 10, \"height\": 10, "
      "\"focal_px\": 5,\n\n \"readout_ms\": ";
  for (const char* value : {"-1", "1000.5", "\"fast\""}) {
    ExpectRigError(head + value + "}]}", 3, "readout_ms");
  }
  // Past a double: the JSON library's error, at the line of the number.
  ExpectRigError(head + "1e999}]}", 3, "1e999");
}

TEST(Rig, UnreadableFile) {
  try {
    ReadRigFile("/nonexistent/rig.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/rig.json");
    EXPECT_NE(e.message().find("cannot open"), std::string::npos);
  }
}

}  // namespace
}  // namespace obsfm
