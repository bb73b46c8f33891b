// End to end on a camera with strong lens distortion: a rendered
// single-camera nadir block, 1200 x 900 at f 935 px with the reported
// factory calibration (k1 0.178, k2 -0.475, k3 0.402), an irregular flight
// (positions off the plan by N(0, 3 m), attitude N(0, 5 deg) on each angle),
// 40 images, MST-Expansion pairs. `obsfm run` with the rig file's factory
// calibration (focal 2 % off) orients every image at the true focal length;
// `obsfm map` on the same database with the rig's focal length 20 % wrong
// is not pulled away from the truth and says so.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "obsfm/io/database.h"
#include "obsfm/util/text_file.h"
#include "test_command.h"

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace obsfm {
namespace {

const std::string kObsfm = OBSFM_BINARY;
constexpr double kTrueFocal = 935;
// Ground sampling distance at the 120 m flight height.
constexpr double kGsd = 120.0 / kTrueFocal;

class DistortedLensE2eTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / "obsfm_distorted_lens_e2e";
    fs::remove_all(root_);
    render_ = RunCommand(fmt::format(
        "{} --out {} --nadir-only --width 1200 --height 900 "
        "--nadir-focal-mm {} --sensor-width-mm 23.4 --k1 0.178 --k2 -0.475 "
        "--k3 0.402 --strips 5 --exposures 8 --attitude-wobble 5 "
        "--position-jitter 3 --rig-distortion --rig-focal-error 0.02 --gcps 0",
        OBSFM_RENDER_BLOCK, Block().string(), kTrueFocal * 23.4 / 1200));
    if (render_.code != 0) return;
    run_ = RunCommand(fmt::format(
        "{} -v 0 run --progress 0 --images {} --pos {} --rig {} --truth {} "
        "--truth-rig {} --out {}",
        kObsfm, (Block() / "images").string(), (Block() / "pos.csv").string(),
        (Block() / "rig.json").string(), (Block() / "truth.csv").string(),
        (Block() / "truth_rig.json").string(), Workspace().string()));
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  static fs::path Block() { return root_ / "block"; }
  static fs::path Workspace() { return root_ / "workspace"; }
  static Json SummaryOf(const fs::path& folder) {
    return Json::parse(ReadFileBytes((folder / "summary.json").string()));
  }

  static fs::path root_;
  static CommandResult render_, run_;
};

fs::path DistortedLensE2eTest::root_;
CommandResult DistortedLensE2eTest::render_, DistortedLensE2eTest::run_;

TEST_F(DistortedLensE2eTest, EveryImageOrientedAtTheTrueFocalLength) {
  ASSERT_EQ(render_.code, 0) << render_.out;
  ASSERT_EQ(run_.code, 0) << run_.out;
  const Json s = SummaryOf(Workspace());
  EXPECT_EQ(s["images_total"], 40);
  EXPECT_EQ(s["images_oriented"], 40);
  EXPECT_LT(s["reprojection_rmse_px"].get<double>(), 0.5);
  EXPECT_LT(s["gt"]["position_rmse_m"].get<double>(), 2 * kGsd);
  ASSERT_EQ(s["calibration"].size(), 1u);
  const Json& camera = s["calibration"][0];
  EXPECT_NEAR(camera["focal_px"].get<double>(), kTrueFocal, 0.01 * kTrueFocal);
  EXPECT_EQ(camera["self_calibration"], "refined");
  // The rig file's distortion is where the curve stays.
  EXPECT_NEAR(camera["radial"][0].get<double>(), 0.178, 0.01);
  EXPECT_TRUE(s["warnings"].empty()) << s["warnings"];
}

TEST_F(DistortedLensE2eTest, ARigFocalLength20PercentOffIsFlaggedNotFollowed) {
  ASSERT_EQ(run_.code, 0) << run_.out;
  // The same database with the rig file's focal length 20 % too long.
  const fs::path out = root_ / "wrong_focal";
  fs::create_directories(out);
  const fs::path db_path = out / "database.db";
  fs::copy_file(Workspace() / "database.db", db_path);
  {
    Database db = Database::Open(db_path.string());
    DbCamera camera = db.ReadCameras().at(0);
    camera.params[0] *= 1.2 / 1.02;
    camera.params[1] *= 1.2 / 1.02;
    db.UpdateCamera(camera);
  }
  const CommandResult map = RunCommand(fmt::format(
      "{} -v 0 map --images {} --pos {} --rig {} --truth {} --truth-rig {} "
      "--database {} --out {}",
      kObsfm, (Block() / "images").string(), (Block() / "pos.csv").string(),
      (Block() / "rig.json").string(), (Block() / "truth.csv").string(),
      (Block() / "truth_rig.json").string(), db_path.string(), out.string()));
  ASSERT_EQ(map.code, 0) << map.out;
  const Json s = SummaryOf(out);
  EXPECT_EQ(s["images_oriented"], 40);
  EXPECT_LT(s["gt"]["position_rmse_m"].get<double>(), 2 * kGsd);
  const Json& camera = s["calibration"][0];
  EXPECT_NEAR(camera["prior_focal_px"].get<double>(), 1.2 * kTrueFocal, 1.0);
  EXPECT_NEAR(camera["focal_px"].get<double>(), kTrueFocal, 0.01 * kTrueFocal);
  EXPECT_EQ(camera["self_calibration"], "refined against the prior");
  bool flagged = false;
  for (const Json& w : s["warnings"]) {
    flagged |=
        w.get<std::string>().find("the prior is wrong") != std::string::npos;
  }
  EXPECT_TRUE(flagged) << s["warnings"];
}

// The global mapper on the same database: as the incremental
// mapper, every image at the true focal length and within 2 GSD.
TEST_F(DistortedLensE2eTest, TheGlobalMapperOrientsItAtTheTrueFocalLength) {
  ASSERT_EQ(run_.code, 0) << run_.out;
  const fs::path out = root_ / "global";
  fs::create_directories(out);
  fs::copy_file(Workspace() / "database.db", out / "database.db");
  const CommandResult map = RunCommand(fmt::format(
      "{} -v 0 map --images {} --pos {} --rig {} --truth {} --truth-rig {} "
      "--database {} --out {} --mapper global",
      kObsfm, (Block() / "images").string(), (Block() / "pos.csv").string(),
      (Block() / "rig.json").string(), (Block() / "truth.csv").string(),
      (Block() / "truth_rig.json").string(), (out / "database.db").string(),
      out.string()));
  ASSERT_EQ(map.code, 0) << map.out;
  const Json s = SummaryOf(out);
  EXPECT_EQ(s["mapper_kind"], "global");
  EXPECT_EQ(s["images_oriented"], 40);
  EXPECT_LT(s["reprojection_rmse_px"].get<double>(), 0.5);
  EXPECT_LT(s["gt"]["position_rmse_m"].get<double>(), 2 * kGsd);
  const Json& camera = s["calibration"][0];
  EXPECT_NEAR(camera["focal_px"].get<double>(), kTrueFocal, 0.01 * kTrueFocal);
  EXPECT_EQ(camera["self_calibration"], "refined");
  EXPECT_TRUE(s["warnings"].empty()) << s["warnings"];
}

// The pairs of a COLMAP pair list, as database pair ids.
std::set<uint64_t> PairIdsOf(const fs::path& list, const Database& db) {
  std::map<std::string, int64_t> ids;
  for (const DbImage& image : db.ReadImages()) ids[image.name] = image.image_id;
  std::set<uint64_t> pairs;
  for (const std::string& line : TextFile::Read(list.string()).lines) {
    const size_t space = line.find(' ');
    pairs.insert(Database::PairId(ids.at(line.substr(0, space)),
                                  ids.at(line.substr(space + 1))));
  }
  return pairs;
}

TEST_F(DistortedLensE2eTest, TheRepairOrientsAtLeastAsManyImagesAsNoRepair) {
  ASSERT_EQ(run_.code, 0) << run_.out;
  const Json with = SummaryOf(Workspace());
  const Json pairs_json = Json::parse(
      ReadFileBytes((Workspace() / "pairs" / "pairs.json").string()));
  const size_t selected = pairs_json["pairs"].get<size_t>();
  const size_t repaired = with["pairs_repaired"].get<size_t>();
  EXPECT_TRUE(with["repair"]["ran"].get<bool>());
  EXPECT_EQ(pairs_json["pairs_repaired"].get<size_t>(), repaired);
  EXPECT_EQ(pairs_json["pairs_matched"].get<size_t>(), selected + repaired);
  EXPECT_EQ(TextFile::Read((Workspace() / "pairs" / "repaired.txt").string())
                .lines.size(),
            repaired);
  EXPECT_EQ(with["repair"]["pairs"].size(), repaired);
  // Within the budget of 2.5 pairs per image.
  EXPECT_LE(selected + repaired, 100u);
  EXPECT_EQ(with["pairs_selected"].get<size_t>(), selected);

  // The same database without the repaired pairs, mapped with --no-repair.
  const fs::path out = root_ / "no_repair";
  fs::create_directories(out);
  const fs::path db_path = out / "database.db";
  fs::copy_file(Workspace() / "database.db", db_path);
  {
    Database db = Database::Open(db_path.string());
    const std::set<uint64_t> keep =
        PairIdsOf(Workspace() / "pairs" / "pairs.txt", db);
    EXPECT_EQ(keep.size(), selected);
    EXPECT_EQ(db.DeletePairsNotIn(keep), repaired);
  }
  const CommandResult map = RunCommand(fmt::format(
      "{} -v 0 map --no-repair --images {} --pos {} --rig {} --database {} "
      "--out {}",
      kObsfm, (Block() / "images").string(), (Block() / "pos.csv").string(),
      (Block() / "rig.json").string(), db_path.string(), out.string()));
  ASSERT_EQ(map.code, 0) << map.out;
  const Json without = SummaryOf(out);
  EXPECT_EQ(without["pairs_repaired"], 0);
  EXPECT_FALSE(without["repair"]["ran"].get<bool>());
  EXPECT_EQ(without["pairs_selected"].get<size_t>(), selected);
  EXPECT_GE(with["images_oriented"].get<size_t>(),
            without["images_oriented"].get<size_t>());
}

}  // namespace
}  // namespace obsfm
