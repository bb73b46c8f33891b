// COLMAP 4 databases both ways. obsfm's 4.x database of a rendered
// five-camera block (two strips of four exposures): its rig, frames and pose
// priors, then COLMAP 4.1.1's pose_prior_mapper and global_mapper on it. A
// COLMAP 4.1.1 database of the Brighton copies, extracted by COLMAP and
// matched by COLMAP or by obsfm, mapped by obsfm and by COLMAP's global
// mapper. The COLMAP parts need `colmap4` (tools/setup.sh installs it from
// ../shared/peers) and skip without it.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "obsfm/io/database.h"
#include "obsfm/util/text_file.h"
#include "test_command.h"

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace obsfm {
namespace {

const std::string kObsfm = OBSFM_BINARY;
constexpr int kExposures = 8, kCameras = 5;

bool HaveColmap4() {
  return std::system("command -v colmap4 > /dev/null 2>&1") == 0;
}

CommandResult Colmap4(const std::string& args) {
  return RunCommand("QT_QPA_PLATFORM=offscreen colmap4 " + args +
                    " --log_target stderr");
}

// A COLMAP model's rigs and frames, converted to text: per rig its sensors'
// sensor_from_rig rotations by camera id, per frame its number of images.
struct ColmapRigs {
  std::map<int64_t, std::map<int64_t, Eigen::Quaterniond>> rigs;
  std::vector<int> frame_sizes;
  int registered_images = 0;
};

ColmapRigs ReadColmapRigs(const fs::path& model) {
  const fs::path text = model.string() + "_txt";
  fs::create_directories(text);
  const CommandResult c =
      Colmap4(fmt::format("model_converter --input_path {} --output_path {} "
                          "--output_type TXT",
                          model.string(), text.string()));
  EXPECT_EQ(c.code, 0) << c.out;
  ColmapRigs out;
  std::istringstream rigs(ReadFileBytes((text / "rigs.txt").string()));
  for (std::string line; std::getline(rigs, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream f(line);
    int64_t rig = 0, n = 0, ref = 0;
    std::string type;
    f >> rig >> n >> type >> ref;
    auto& sensors = out.rigs[rig];
    sensors[ref] = Eigen::Quaterniond::Identity();
    for (int64_t k = 1; k < n; ++k) {
      int64_t id = 0, has_pose = 0;
      f >> type >> id >> has_pose;
      double v[7] = {1, 0, 0, 0, 0, 0, 0};
      if (has_pose)
        for (double& x : v) f >> x;
      sensors[id] = Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
    }
  }
  std::istringstream frames(ReadFileBytes((text / "frames.txt").string()));
  for (std::string line; std::getline(frames, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream f(line);
    double skip = 0;
    for (int k = 0; k < 9; ++k) f >> skip;
    int n = 0;
    f >> n;
    out.frame_sizes.push_back(n);
    out.registered_images += n;
  }
  return out;
}

class Colmap4E2eTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / "obsfm_colmap4_e2e";
    fs::remove_all(root_);
    render_ = RunCommand(fmt::format(
        "{} --out {} --strips 2 --exposures 4 --width 800 --height 600 "
        "--gcps 0",
        OBSFM_RENDER_BLOCK, (root_ / "block").string()));
    if (render_.code != 0) return;
    const fs::path b = root_ / "block";
    run_ = RunCommand(fmt::format(
        "{} -v 0 run --progress 0 --images {} --pos {} --rig {} --truth {} "
        "--out {} --database-schema 4",
        kObsfm, (b / "images").string(), (b / "pos.csv").string(),
        (b / "rig.json").string(), (b / "truth.csv").string(),
        (root_ / "run").string()));
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }
  static fs::path Database4() { return root_ / "run" / "database.db"; }
  // A copy of obsfm's database for COLMAP to change.
  static fs::path CopyOfDatabase(const std::string& name) {
    const fs::path to = root_ / (name + ".db");
    fs::copy_file(Database4(), to, fs::copy_options::overwrite_existing);
    return to;
  }

  static fs::path root_;
  static CommandResult render_, run_;
};

fs::path Colmap4E2eTest::root_;
CommandResult Colmap4E2eTest::render_, Colmap4E2eTest::run_;

TEST_F(Colmap4E2eTest, ObsfmWritesTheRigItsFramesAndThePriors) {
  ASSERT_EQ(render_.code, 0) << render_.out;
  ASSERT_EQ(run_.code, 0) << run_.out;
  const Database db = Database::OpenExisting(Database4().string());
  EXPECT_EQ(db.schema(), DatabaseSchema::kColmap4);
  const std::vector<DbRig> rigs = db.ReadRigs();
  ASSERT_EQ(rigs.size(), 1u);
  ASSERT_EQ(rigs[0].cameras.size(), kCameras - 1u);
  for (const auto& [camera, pose] : rigs[0].cameras) {
    ASSERT_TRUE(pose.has_value());
    // The rig file's obliques: 45 deg from the nadir camera, no lever arm.
    EXPECT_NEAR(Eigen::AngleAxisd(pose->rotation).angle() * 180 / M_PI, 45,
                1e-9)
        << camera;
    EXPECT_LT(pose->translation.norm(), 1e-12) << camera;
  }
  std::map<int64_t, std::string> names;
  std::vector<DbImage> images = db.ReadImages();
  for (const DbImage& image : images) {
    names[image.image_id] = image.name;
    EXPECT_EQ(image.prior_frame, PriorPositionFrame::kWgs84) << image.name;
    // The POS file's sigmas, 1 m and 1.5 m.
    EXPECT_EQ(image.prior_covariance,
              Eigen::Matrix3d(Eigen::Vector3d(1, 1, 2.25).asDiagonal()))
        << image.name;
    EXPECT_TRUE(image.prior_gravity.allFinite()) << image.name;
  }
  EXPECT_EQ(images.size(), static_cast<size_t>(kExposures * kCameras));
  const std::vector<DbFrame> frames = db.ReadFrames();
  ASSERT_EQ(frames.size(), static_cast<size_t>(kExposures));
  for (const DbFrame& frame : frames) {
    ASSERT_EQ(frame.image_ids.size(), static_cast<size_t>(kCameras));
    const std::string exposure = names[frame.image_ids[0]].substr(0, 11);
    for (const int64_t id : frame.image_ids)
      EXPECT_EQ(names[id].substr(0, 11), exposure);
  }
  const Json summary =
      Json::parse(ReadFileBytes((root_ / "run" / "summary.json").string()));
  EXPECT_EQ(summary["images_oriented"], kExposures * kCameras);
  EXPECT_LT(summary["gt"]["position_rmse_m"].get<double>(), 0.2);
  EXPECT_TRUE(fs::exists(root_ / "run" / "sparse" / "frames.txt"));
}

// COLMAP 4.1.1 finds the rig: one frame per exposure, the sensors where
// obsfm put them.
TEST_F(Colmap4E2eTest, Colmap4MapsObsfmsDatabaseAsOneRig) {
  ASSERT_EQ(run_.code, 0) << run_.out;
  if (!HaveColmap4()) GTEST_SKIP() << "colmap4 is not installed";
  const Database db = Database::OpenExisting(Database4().string());
  std::map<int64_t, Eigen::Quaterniond> ours;
  const std::vector<DbRig> rigs = db.ReadRigs();
  ASSERT_EQ(rigs.size(), 1u);
  for (const auto& [camera, pose] : rigs[0].cameras)
    ours[camera] = pose->rotation;
  const fs::path images = root_ / "block" / "images";
  for (const std::string mapper : {"pose_prior_mapper", "global_mapper"}) {
    const fs::path out = root_ / mapper;
    fs::create_directories(out);
    const CommandResult c = Colmap4(fmt::format(
        "{} --database_path {} --image_path {} --output_path {}", mapper,
        CopyOfDatabase(mapper).string(), images.string(), out.string()));
    ASSERT_EQ(c.code, 0) << c.out;
    const ColmapRigs model = ReadColmapRigs(out / "0");
    EXPECT_EQ(model.frame_sizes, std::vector<int>(kExposures, kCameras))
        << mapper;
    ASSERT_EQ(model.rigs.size(), 1u) << mapper;
    const auto& sensors = model.rigs.begin()->second;
    EXPECT_EQ(sensors.size(), static_cast<size_t>(kCameras)) << mapper;
    for (const auto& [camera, rotation] : ours) {
      ASSERT_TRUE(sensors.count(camera)) << mapper << " " << camera;
      EXPECT_LT(sensors.at(camera).angularDistance(rotation) * 180 / M_PI, 0.1)
          << mapper << " camera " << camera;
    }
  }
}

// Per image name its pose line (QW QX QY QZ TX TY TZ) in a text model.
std::map<std::string, std::vector<double>> PosesOf(const fs::path& images_txt) {
  std::map<std::string, std::vector<double>> poses;
  std::istringstream in(ReadFileBytes(images_txt.string()));
  bool pose_line = true;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    if (pose_line) {
      std::istringstream f(line);
      int64_t id = 0, camera = 0;
      std::vector<double> v(7);
      std::string name;
      f >> id;
      for (double& x : v) f >> x;
      f >> camera >> name;
      poses[name] = v;
    }
    pose_line = !pose_line;
  }
  return poses;
}

// COLMAP 4.1.1 reads obsfm's models with their rigs and frames: the run's
// (independent poses) as a rig per camera and each image's pose as written,
// a map with rig constraints as one rig and a frame per exposure.
TEST_F(Colmap4E2eTest, Colmap4ReadsObsfmsModels) {
  ASSERT_EQ(run_.code, 0) << run_.out;
  if (!HaveColmap4()) GTEST_SKIP() << "colmap4 is not installed";
  const fs::path sparse = root_ / "run" / "sparse";
  const ColmapRigs independent = ReadColmapRigs(sparse);
  EXPECT_EQ(independent.rigs.size(), static_cast<size_t>(kCameras));
  EXPECT_EQ(independent.frame_sizes,
            std::vector<int>(kExposures * kCameras, 1));
  const auto ours = PosesOf(sparse / "images.txt");
  const auto read = PosesOf(sparse.string() + "_txt/images.txt");
  ASSERT_EQ(read.size(), ours.size());
  for (const auto& [name, pose] : ours) {
    for (int k = 0; k < 7; ++k)
      EXPECT_NEAR(read.at(name)[k], pose[k], 1e-9) << name;
  }

  const fs::path b = root_ / "block";
  const fs::path rigged = root_ / "rig_constraints";
  const CommandResult c = RunCommand(fmt::format(
      "{} -v 0 map --database {} --images {} --pos {} --rig {} --out {} "
      "--rig-constraints",
      kObsfm, CopyOfDatabase("rig_constraints").string(),
      (b / "images").string(), (b / "pos.csv").string(),
      (b / "rig.json").string(), rigged.string()));
  ASSERT_EQ(c.code, 0) << c.out;
  const ColmapRigs rig = ReadColmapRigs(rigged / "sparse");
  EXPECT_EQ(rig.rigs.size(), 1u);
  EXPECT_EQ(rig.frame_sizes, std::vector<int>(kExposures, kCameras));
}

// The Brighton copies: COLMAP 4.1.1 extracts (and matches, or obsfm does),
// obsfm maps what COLMAP's global mapper maps, and COLMAP still reads the
// database obsfm matched.
TEST_F(Colmap4E2eTest, ObsfmMapsADatabaseColmap4Made) {
  if (!HaveColmap4()) GTEST_SKIP() << "colmap4 is not installed";
  const fs::path images =
      fs::path(OBSFM_TEST_DATA_DIR) / "brighton_beach" / "images";
  const fs::path dir = root_ / "brighton";
  fs::create_directories(dir);
  const fs::path extracted = dir / "extracted.db";
  CommandResult c = Colmap4(
      fmt::format("feature_extractor --database_path {} --image_path {} "
                  "--ImageReader.single_camera 1 --FeatureExtraction.use_gpu 0",
                  extracted.string(), images.string()));
  ASSERT_EQ(c.code, 0) << c.out;
  const fs::path matched = dir / "matched.db";
  fs::copy_file(extracted, matched);
  c = Colmap4(fmt::format(
      "exhaustive_matcher --database_path {} --FeatureMatching.use_gpu 0",
      matched.string()));
  ASSERT_EQ(c.code, 0) << c.out;
  const fs::path theirs = dir / "colmap_global";
  fs::create_directories(theirs);
  fs::copy_file(matched, dir / "for_colmap.db");
  c = Colmap4(fmt::format(
      "global_mapper --database_path {} --image_path {} --output_path {}",
      (dir / "for_colmap.db").string(), images.string(), theirs.string()));
  ASSERT_EQ(c.code, 0) << c.out;
  const int colmap_oriented = ReadColmapRigs(theirs / "0").registered_images;
  EXPECT_GE(colmap_oriented, 12);

  c = RunCommand(fmt::format("{} -v 0 map --database {} --images {} --out {}",
                             kObsfm, matched.string(), images.string(),
                             (dir / "obsfm_map").string()));
  ASSERT_EQ(c.code, 0) << c.out;
  const Json ours =
      Json::parse(ReadFileBytes((dir / "obsfm_map" / "summary.json").string()));
  EXPECT_GE(ours["images_oriented"].get<int>(), colmap_oriented);
  // The WGS84 priors became local ENU metres: the model is georeferenced.
  EXPECT_TRUE(ours["georeferenced"].get<bool>());

  // obsfm's pairs and matching on COLMAP's extraction: matches and
  // two-view geometries in COLMAP 4's tables, nothing of obsfm's beside
  // them (matching keeps no notes).
  const fs::path pairs = dir / "pairs";
  c = RunCommand(fmt::format("{} -v 0 pairs --images {} --out {}", kObsfm,
                             images.string(), pairs.string()));
  ASSERT_EQ(c.code, 0) << c.out;
  c = RunCommand(fmt::format("{} -v 0 match --database {} --pairs {}", kObsfm,
                             extracted.string(),
                             (pairs / "pairs.txt").string()));
  ASSERT_EQ(c.code, 0) << c.out;
  EXPECT_EQ(Database::OpenExisting(extracted.string()).schema(),
            DatabaseSchema::kColmap4);
  c = RunCommand("sqlite3 " + extracted.string() +
                 " \"SELECT COUNT(*) FROM sqlite_master WHERE name LIKE "
                 "'obsfm_%'; SELECT COUNT(*) FROM two_view_geometries;\"");
  ASSERT_EQ(c.code, 0) << c.out;
  std::istringstream counts(c.out);
  int own_tables = -1, geometries = -1;
  counts >> own_tables >> geometries;
  EXPECT_EQ(own_tables, 0);
  EXPECT_GT(geometries, 20);
  c = RunCommand(fmt::format("{} -v 0 map --database {} --images {} --out {}",
                             kObsfm, extracted.string(), images.string(),
                             (dir / "obsfm_both").string()));
  ASSERT_EQ(c.code, 0) << c.out;
  const Json both = Json::parse(
      ReadFileBytes((dir / "obsfm_both" / "summary.json").string()));
  EXPECT_GE(both["images_oriented"].get<int>(), colmap_oriented);
  const fs::path again = dir / "colmap_on_obsfm";
  fs::create_directories(again);
  c = Colmap4(fmt::format(
      "global_mapper --database_path {} --image_path {} --output_path {}",
      extracted.string(), images.string(), again.string()));
  ASSERT_EQ(c.code, 0) << c.out;
  EXPECT_GE(ReadColmapRigs(again / "0").registered_images, 12);
}

}  // namespace
}  // namespace obsfm
