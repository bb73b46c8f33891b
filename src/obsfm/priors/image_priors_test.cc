#include "obsfm/priors/image_priors.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "obsfm/geometry/rotation.h"
#include "obsfm/priors/attitude.h"
#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"

namespace obsfm {
namespace {

std::vector<std::string> Lines(const std::string& text) {
  return SplitLines(text);
}

const char* kTwoCameraRig = R"({"cameras": [
  {"id": "N", "width": 600, "height": 400, "focal_px": 500,
   "image_pattern": "*_N.jpg"},
  {"id": "F", "width": 600, "height": 400, "focal_px": 500,
   "mount": {"pitch": 45}, "image_pattern": "*_F.jpg"}],
  "ground_elevation": 10})";

void ExpectBlockError(const std::string& pos_text, const std::string& rig_text,
                      int line, const std::string& fragment,
                      const std::string& folder = "") {
  const PosData pos = ParsePos(Lines(pos_text), "pos.csv");
  const Rig rig = ParseRig(rig_text, "rig.json");
  try {
    BuildPriorBlock(pos, rig, {}, folder);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "pos.csv");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(e.message().find(fragment), std::string::npos) << e.what();
  }
}

// A receiver without a fix (0, 0) and a flipped longitude reference put
// two images thousands of km away: they are left out by name, the block's
// frame is the others'.
TEST(ImagePriors, ImagesFarFromTheBlockAreLeftOutByName) {
  const PosData pos = ParsePos(Lines("image,lat,lon,alt\n"
                                     "a_N.jpg,50.8200,-1.3000,110\n"
                                     "b_N.jpg,50.8203,-1.3000,110\n"
                                     "c_N.jpg,0,0,110\n"
                                     "d_N.jpg,50.8206,1.3000,110\n"
                                     "e_N.jpg,50.8209,-1.3000,110\n"),
                               "pos.csv");
  const PriorBlock block =
      BuildPriorBlock(pos, ParseRig(kTwoCameraRig, "rig.json"), {});
  ASSERT_EQ(block.images.size(), 3u);
  EXPECT_EQ(block.images[2].name, "e_N.jpg");
  ASSERT_EQ(block.far_images.size(), 2u);
  EXPECT_NE(block.far_images[0].find("pos.csv:4: image \"c_N.jpg\" has its "
                                     "GNSS position 5"),
            std::string::npos)
      << block.far_images[0];
  // 2.6 deg of longitude at 50.8 deg N: 183 km.
  EXPECT_NE(block.far_images[1].find("pos.csv:5: image \"d_N.jpg\""),
            std::string::npos)
      << block.far_images[1];
  ASSERT_TRUE(block.enu);
  EXPECT_NEAR(block.enu->lat0(), 50.8204, 1e-9);
}

TEST(ImagePriors, CamerasByPatternAndColumnExposuresShared) {
  const PosData pos = ParsePos(Lines("image,x,y,z,yaw,pitch,roll\n"
                                     "a_N.jpg,0,0,110,0,0,0\n"
                                     "a_F.jpg,0,0,110,0,0,0\n"
                                     "b_N.jpg,0,50,110,0,0,0\n"
                                     "b_F.jpg,0,50,110,0,0,0\n"),
                               "pos.csv");
  const PriorBlock block =
      BuildPriorBlock(pos, ParseRig(kTwoCameraRig, "rig.json"), {});
  ASSERT_EQ(block.images.size(), 4u);
  EXPECT_EQ(block.images[0].camera, 0);
  EXPECT_EQ(block.images[1].camera, 1);
  EXPECT_EQ(block.images[0].exposure, 0);
  EXPECT_EQ(block.images[1].exposure, 0);
  EXPECT_EQ(block.images[2].exposure, 1);
  EXPECT_EQ(block.NumExposures(), 2);
  EXPECT_EQ(block.ground_source, "rig");
  EXPECT_DOUBLE_EQ(block.ground_z, 10.0);
  // Nadir footprint: 100 m above ground, 600 x 400 px at f = 500: 120 x 80 m.
  EXPECT_NEAR(block.images[0].footprint.Area(), 120.0 * 80.0, 1e-6);
  // The forward camera looks 45 deg ahead: axis point 100 m north.
  EXPECT_NEAR(block.images[1].footprint.axis_point.y(), 100.0, 1e-9);
}

TEST(ImagePriors, HeadingFromTheFlightDirectionWhenNoAttitude) {
  // Two strips: east along y = 0, then west along y = 100 (serpentine).
  std::string text = "image,x,y,z\n";
  for (int i = 0; i < 5; ++i)
    text += fmt::format("s0_{},{},0,100\n", i, i * 20);
  for (int i = 0; i < 5; ++i) {
    text += fmt::format("s1_{},{},100,100\n", i, 80 - i * 20);
  }
  const PosData pos = ParsePos(Lines(text), "pos.csv");
  const Rig rig = ParseRig(
      R"({"cameras": [{"id": "N", "width": 600, "height": 400, "focal_px": 500}],
          "ground_elevation": 0})",
      "rig.json");
  const PriorBlock block = BuildPriorBlock(pos, rig, {});
  for (int i = 0; i < 10; ++i) {
    const double expected = i < 5 ? 90.0 : 270.0;
    const Eigen::Vector3d nose = block.images[i].world_from_platform.col(0);
    EXPECT_NEAR(HeadingOfDirection(nose.head<2>()), expected, 1e-9)
        << block.images[i].name;
    EXPECT_NEAR(nose.z(), 0.0, 1e-12);  // level
  }
}

TEST(ImagePriors, HeadingsFromTrackHandlesSingleAndRepeatedPositions) {
  EXPECT_EQ(HeadingsFromTrack({}).size(), 0u);
  EXPECT_EQ(HeadingsFromTrack({Eigen::Vector3d(1, 2, 3)}),
            std::vector<double>{0.0});
  const auto h =
      HeadingsFromTrack({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 0),
                         Eigen::Vector3d(0, 5, 0)});
  EXPECT_NEAR(h[2], 0.0, 1e-12);
  EXPECT_NEAR(h[1], 0.0, 1e-12);
}

TEST(ImagePriors, OmegaPhiKappaGiveTheCameraRotationDirectly) {
  const PosData pos = ParsePos(
      Lines("image,x,y,z,omega,phi,kappa,camera\na,0,0,100,5,-3,40,F\n"),
      "pos.csv");
  const PriorBlock block =
      BuildPriorBlock(pos, ParseRig(kTwoCameraRig, "rig.json"), {});
  EXPECT_LT(RotationAngleDeg(block.images[0].pose.WorldFromCam(),
                             WorldFromCameraOpk(5, -3, 40)),
            1e-9);
}

TEST(ImagePriors, GeodeticPositionsInAnEnuFrameAroundTheBlockCentre) {
  const PosData pos = ParsePos(Lines("image,lat,lon,alt\n"
                                     "a,30.0,114.0,200\n"
                                     "b,30.001,114.0,200\n"),
                               "pos.csv");
  const Rig rig = ParseRig(
      R"({"cameras": [{"width": 600, "height": 400, "focal_px": 500}],
          "ground_elevation": 50})",
      "rig.json");
  const PriorBlock block = BuildPriorBlock(pos, rig, {});
  ASSERT_TRUE(block.enu);
  EXPECT_NEAR(block.enu->lat0(), 30.0005, 1e-12);
  const Eigen::Vector3d& a = block.images[0].gnss_position;
  const Eigen::Vector3d& b = block.images[1].gnss_position;
  EXPECT_NEAR(a.y(), -b.y(), 1e-3);
  EXPECT_NEAR(b.y() - a.y(), 110.85, 0.05);  // 0.001 deg of latitude at 30 N
  EXPECT_NEAR(block.ground_z, 50.0, 1e-9);
  EXPECT_NEAR(a.z(), 200.0, 0.01);
}

TEST(ImagePriors, GroundElevationPrecedence) {
  const PosData pos =
      ParsePos(Lines("image,x,y,z\na,0,0,120\nb,10,0,130\n"), "p");
  Rig rig = ParseRig(
      R"({"cameras": [{"width": 60, "height": 40, "focal_px": 50}]})", "r");
  PriorOptions options;
  EXPECT_EQ(BuildPriorBlock(pos, rig, options).ground_source, "assumed");
  EXPECT_NEAR(BuildPriorBlock(pos, rig, options).ground_z, 130.0 - 100.0, 1e-9);
  EXPECT_EQ(BuildPriorBlock(pos, rig, options, "", 7.0).ground_source, "exif");
  rig.ground_elevation = 3.0;
  EXPECT_DOUBLE_EQ(BuildPriorBlock(pos, rig, options, "", 7.0).ground_z, 3.0);
  options.ground_elevation = 1.0;
  EXPECT_DOUBLE_EQ(BuildPriorBlock(pos, rig, options, "", 7.0).ground_z, 1.0);
}

TEST(ImagePriors, BadInputNamesThePosLine) {
  ExpectBlockError("image,x,y,z,camera\na_N.jpg,0,0,100,N\nb.jpg,0,0,100,X\n",
                   kTwoCameraRig, 3,
                   "unknown rig camera \"X\" (the rig has: N, F)");
  ExpectBlockError("image,x,y,z\na_N.jpg,0,0,100\nb.jpg,0,0,100\n",
                   kTwoCameraRig, 3, "cannot tell which rig camera");
  const std::string overlapping = R"({"cameras": [
    {"id": "A", "width": 6, "height": 4, "focal_px": 5, "image_pattern": "*.jpg"},
    {"id": "B", "width": 6, "height": 4, "focal_px": 5, "image_pattern": "x*"}]})";
  ExpectBlockError("image,x,y,z\nx.jpg,0,0,100\n", overlapping, 2,
                   "matches the image_pattern of several");

  const auto dir =
      std::filesystem::temp_directory_path() / "obsfm_priors_folder";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "a_N.jpg") << "x";
  ExpectBlockError(
      "image,x,y,z\na_N.jpg,0,0,100\nb_N.jpg,0,0,100\n", kTwoCameraRig, 3,
      "image \"b_N.jpg\" is not in the image folder", dir.string());
  std::filesystem::remove_all(dir);
}

TEST(ImagePriors, DegenerateInputsDoNotCrash) {
  // One image; all images at one position; a camera below the ground.
  const Rig rig = ParseRig(
      R"({"cameras": [{"width": 60, "height": 40, "focal_px": 50}],
          "ground_elevation": 0})",
      "r");
  const PriorBlock one = BuildPriorBlock(
      ParsePos(Lines("image,x,y,z\na,0,0,100\n"), "p"), rig, {});
  EXPECT_TRUE(one.images[0].footprint.valid);
  const PriorBlock same = BuildPriorBlock(
      ParsePos(Lines("image,x,y,z\na,5,5,100\nb,5,5,100\nc,5,5,100\n"), "p"),
      rig, {});
  EXPECT_EQ(same.NumExposures(), 1);
  const PriorBlock under = BuildPriorBlock(
      ParsePos(Lines("image,x,y,z\na,0,0,-5\nb,0,10,100\n"), "p"), rig, {});
  EXPECT_FALSE(under.images[0].footprint.valid);
  EXPECT_EQ(under.NumInvalidFootprints(), 1);
  EXPECT_FALSE(under.FootprintExtent().IsEmpty());
}

}  // namespace
}  // namespace obsfm
