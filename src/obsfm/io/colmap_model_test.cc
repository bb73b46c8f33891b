#include "obsfm/io/colmap_model.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "obsfm/scene/colmap_camera.h"
#include "obsfm/testing/test_dir.h"
#include "obsfm/util/error.h"

namespace obsfm {
namespace {

Reconstruction SmallModel() {
  Reconstruction rec;
  SfmCamera camera;
  camera.camera_id = 3;
  camera.intrinsics.width = 640;
  camera.intrinsics.height = 480;
  camera.intrinsics.focal_px = 500.25;
  camera.intrinsics.cx = 320.5;
  camera.intrinsics.cy = 240.5;
  camera.intrinsics.k1 = -0.1;
  camera.intrinsics.p2 = 0.001;
  rec.cameras[3] = camera;
  for (int64_t id : {1, 2}) {
    SfmImage image;
    image.image_id = id;
    image.name = "img " + std::to_string(id) + ".jpg";  // names may have spaces
    image.camera_id = 3;
    image.registered = true;
    image.cam_from_world.rotation = Eigen::Quaterniond(
        Eigen::AngleAxisd(0.1 * id, Eigen::Vector3d::UnitY()));
    image.cam_from_world.translation = Eigen::Vector3d(id, -2, 0.5);
    image.points2D = {{10.5, 20.25}, {100, 200}, {300.125, 50}};
    image.point3D_ids.assign(3, -1);
    rec.images[id] = image;
  }
  const int64_t p = rec.AddPoint({1, 2, 3}, {{1, 0}, {2, 2}});
  rec.mutable_point(p).color = {10, 20, 30};
  rec.mutable_point(p).error = 0.5;
  return rec;
}

TEST(ColmapModel, TextModelRoundTrips) {
  ScopedTestDir dir;
  const Reconstruction a = SmallModel();
  WriteColmapTextModel(a, dir.path().string());
  const Reconstruction b = ReadColmapTextModel(dir.path().string());
  ASSERT_EQ(b.cameras.size(), 1u);
  const CameraIntrinsics& k = b.cameras.at(3).intrinsics;
  EXPECT_EQ(k.width, 640);
  EXPECT_DOUBLE_EQ(k.focal_px, 500.25);
  EXPECT_DOUBLE_EQ(k.k1, -0.1);
  EXPECT_DOUBLE_EQ(k.p2, 0.001);
  ASSERT_EQ(b.images.size(), 2u);
  for (const auto& [id, image] : a.images) {
    const SfmImage& c = b.images.at(id);
    EXPECT_EQ(c.name, image.name);
    EXPECT_TRUE(
        c.cam_from_world.rotation.isApprox(image.cam_from_world.rotation));
    EXPECT_TRUE(c.cam_from_world.translation.isApprox(
        image.cam_from_world.translation));
    EXPECT_EQ(c.points2D, image.points2D);
    EXPECT_EQ(c.point3D_ids.size(), 3u);
  }
  ASSERT_EQ(b.points().size(), 1u);
  const SfmPoint& p = b.points().begin()->second;
  EXPECT_EQ(p.xyz, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(p.track, (std::vector<TrackElement>{{1, 0}, {2, 2}}));
  EXPECT_EQ(int(p.color[2]), 30);
  EXPECT_EQ(b.images.at(2).point3D_ids[2], b.points().begin()->first);
}

std::vector<std::string> DataLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] != '#') lines.push_back(line);
  }
  return lines;
}

// Independent image poses: each camera its own rig, each image its own
// frame with the image's pose.
TEST(ColmapModel, RigsAndFramesOfIndependentImages) {
  ScopedTestDir dir;
  WriteColmapRigsAndFrames(SmallModel(), dir.path().string());
  EXPECT_EQ(DataLines((dir.path() / "rigs.txt").string()),
            std::vector<std::string>{"3 1 CAMERA 3"});
  const std::vector<std::string> frames =
      DataLines((dir.path() / "frames.txt").string());
  ASSERT_EQ(frames.size(), 2u);
  // Image 1: 0.1 rad about y, translation (1, -2, 0.5).
  EXPECT_EQ(frames[0].substr(0, 4), "1 3 ");
  EXPECT_NE(frames[0].find(" 1 -2 0.5 1 CAMERA 3 1"), std::string::npos)
      << frames[0];
  EXPECT_NE(frames[0].find(fmt::format("{:.17g}", std::cos(0.05))),
            std::string::npos)
      << frames[0];
  // Binary: 1 rig (id 3, 1 sensor, CAMERA 3): 8 + 4 + 4 + 4 + 4 bytes;
  // 2 frames of 1 image: 8 + 2 * (4 + 4 + 56 + 4 + 16) bytes.
  EXPECT_EQ(std::filesystem::file_size(dir.path() / "rigs.bin"), 24u);
  EXPECT_EQ(std::filesystem::file_size(dir.path() / "frames.bin"), 176u);
}

// Images of one exposure in one rig pose (rig constraints): one rig of the
// cameras, a frame per exposure holding the rig's pose.
TEST(ColmapModel, RigsAndFramesOfARig) {
  Reconstruction rec = SmallModel();
  SfmCamera second = rec.cameras.at(3);
  second.camera_id = 4;
  rec.cameras[4] = second;
  const Rigid3d cam4_from_rig{
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitX())),
      Eigen::Vector3d(0.1, 0, 0)};
  rec.cam_from_rig[3] = Rigid3d();
  rec.cam_from_rig[4] = cam4_from_rig;
  for (auto& [id, image] : rec.images) image.exposure = 7;
  SfmImage& two = rec.images.at(2);
  two.camera_id = 4;
  const Rigid3d& rig_from_world = rec.images.at(1).cam_from_world;
  two.cam_from_world = {cam4_from_rig.rotation * rig_from_world.rotation,
                        cam4_from_rig * rig_from_world.translation};
  ScopedTestDir dir;
  WriteColmapRigsAndFrames(rec, dir.path().string());
  const std::vector<std::string> rigs =
      DataLines((dir.path() / "rigs.txt").string());
  ASSERT_EQ(rigs.size(), 1u);
  // Rig 1 of 2 cameras, 3 its reference, 4 with its pose: 45 deg about x.
  EXPECT_EQ(rigs[0].substr(0, 24), "1 2 CAMERA 3 CAMERA 4 1 ");
  EXPECT_NE(rigs[0].find(fmt::format("{:.17g} {:.17g} 0 0", std::cos(M_PI / 8),
                                     std::sin(M_PI / 8))),
            std::string::npos)
      << rigs[0];
  EXPECT_NE(rigs[0].find(" 0.10000000000000001 0 0"), std::string::npos)
      << rigs[0];
  const std::vector<std::string> frames =
      DataLines((dir.path() / "frames.txt").string());
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_NE(frames[0].find(" 1 -2 0.5 2 CAMERA 3 1 CAMERA 4 2"),
            std::string::npos)
      << frames[0];

  // A model whose exposure is not one rig pose gets a frame per image.
  rec.images.at(2).cam_from_world.translation.x() += 0.01;
  WriteColmapRigsAndFrames(rec, dir.path().string());
  EXPECT_EQ(DataLines((dir.path() / "frames.txt").string()).size(), 2u);
  EXPECT_EQ(DataLines((dir.path() / "rigs.txt").string()).size(), 2u);
}

// The simplest COLMAP model that holds a camera, its parameters in COLMAP's
// order, and back.
TEST(ColmapCamera, SimplestModelHoldsTheIntrinsicsExactly) {
  CameraIntrinsics in;
  in.width = 1200;
  in.height = 900;
  in.focal_px = 935;
  in.cx = 600;
  in.cy = 450;
  EXPECT_EQ(SimplestColmapModel(in), CameraModelId::kSimpleRadial);
  EXPECT_EQ(ColmapParams(CameraModelId::kSimpleRadial, in),
            (std::vector<double>{935, 600, 450, 0}));
  in.k1 = 0.178;
  in.k2 = -0.475;
  EXPECT_EQ(SimplestColmapModel(in), CameraModelId::kRadial);
  EXPECT_EQ(ColmapParams(CameraModelId::kRadial, in),
            (std::vector<double>{935, 600, 450, 0.178, -0.475}));
  EXPECT_THROW(ColmapParams(CameraModelId::kSimpleRadial, in),
               std::invalid_argument);
  in.p1 = 1e-4;
  EXPECT_EQ(SimplestColmapModel(in), CameraModelId::kOpenCv);
  in.k3 = 0.402;
  EXPECT_EQ(SimplestColmapModel(in), CameraModelId::kFullOpenCv);
  EXPECT_THROW(ColmapParams(CameraModelId::kOpenCv, in), std::invalid_argument);
  for (const CameraModelId m :
       {CameraModelId::kFullOpenCv, SimplestColmapModel(in)}) {
    const CameraIntrinsics back = IntrinsicsFromColmap(
        static_cast<int>(m), ColmapParams(m, in), in.width, in.height);
    EXPECT_EQ(back.Params(), in.Params());
  }
  EXPECT_EQ(ColmapModelFromName("RADIAL"), CameraModelId::kRadial);
  EXPECT_FALSE(ColmapModelFromName("radial"));

  // The export keeps a database model that holds the refined camera (one
  // `--colmap-camera-model` chose), and falls back when it cannot.
  CameraIntrinsics radial = in;
  radial.p1 = radial.p2 = radial.k3 = 0;
  const int full = static_cast<int>(CameraModelId::kFullOpenCv);
  const int simple = static_cast<int>(CameraModelId::kSimpleRadial);
  EXPECT_EQ(ExportColmapModel(radial, full), CameraModelId::kFullOpenCv);
  EXPECT_EQ(ExportColmapModel(radial, simple), CameraModelId::kRadial);
  EXPECT_EQ(ExportColmapModel(radial, -1), CameraModelId::kRadial);
  radial.k2 = 0;
  EXPECT_EQ(ExportColmapModel(radial, simple), CameraModelId::kSimpleRadial);
}

// COLMAP 3.8's binary layout, sizes counted by hand; `colmap
// model_analyzer` reads these files in tests/extract_cli_test.
TEST(ColmapModel, BinaryModelHasColmapsLayout) {
  ScopedTestDir dir;
  WriteColmapBinaryModel(SmallModel(), dir.path().string());
  // count, then id u32, model i32, width u64, height u64, and OPENCV's 8
  // doubles (the simplest model with p2).
  EXPECT_EQ(std::filesystem::file_size(dir / "cameras.bin"), 8u + 24u + 64u);
  // count, then per image id u32, 7 doubles, camera u32, "img N.jpg\0",
  // count u64, 3 x (x, y doubles, point id u64).
  EXPECT_EQ(std::filesystem::file_size(dir / "images.bin"),
            8u + 2 * (4u + 56u + 4u + 10u + 8u + 3 * 24u));
  // count, then id u64, xyz, rgb, error, track length u64, 2 x (u32, u32).
  EXPECT_EQ(std::filesystem::file_size(dir / "points3D.bin"),
            8u + 8u + 24u + 3u + 8u + 8u + 2 * 8u);
  std::ifstream in(dir / "images.bin", std::ios::binary);
  uint64_t count = 0;
  uint32_t id = 0;
  double qw = 0;
  in.read(reinterpret_cast<char*>(&count), 8);
  in.read(reinterpret_cast<char*>(&id), 4);
  in.read(reinterpret_cast<char*>(&qw), 8);
  EXPECT_EQ(count, 2u);
  EXPECT_EQ(id, 1u);
  EXPECT_NEAR(qw, std::cos(0.05), 1e-15);
}

TEST(ColmapModel, BadLinesNameFileAndLine) {
  ScopedTestDir dir;
  WriteColmapTextModel(SmallModel(), dir.path().string());
  std::ofstream(dir.path() / "points3D.txt", std::ios::app)
      << "7 1 2 3 0 0 0 0.1 9 0\n";  // image 9 does not exist
  try {
    ReadColmapTextModel(dir.path().string());
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("points3D.txt:5:"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace obsfm
