// End to end on a rolling-shutter camera: a rendered nadir block, 1000 x 750
// at f 684 px with strong distortion (k1 -0.12, k2 0.03, a factory
// calibration in the rig file), read out in 45 ms while flying 14 m/s at
// 80 m and turning at 4 deg/s (standard deviation per axis), three short
// strips of five images at 65 % forward and 40 % side overlap. With the
// readout in the rig file `run` models the shutter; `map --rolling-shutter
// off` on the same database shows what a global-shutter model makes of it.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "obsfm/util/text_file.h"
#include "test_command.h"

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace obsfm {
namespace {

const std::string kObsfm = OBSFM_BINARY;
constexpr double kTrueFocal = 16.0 / 23.4 * 1000;
constexpr int kImages = 15;

class RollingShutterE2eTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / "obsfm_rolling_shutter_e2e";
    fs::remove_all(root_);
    render_ = RunCommand(fmt::format(
        "{} --out {} --nadir-only --width 1000 --height 750 --k1 -0.12 "
        "--k2 0.03 --strips 3 --exposures 5 --flight-height 80 "
        "--forward-overlap 0.65 --side-overlap 0.4 --readout-ms 45 "
        "--ground-speed 14 --turn-rate 4 --rig-distortion --gcps 0",
        OBSFM_RENDER_BLOCK, Block().string()));
    if (render_.code != 0) return;
    run_ =
        RunCommand(fmt::format("{} -v 0 run --progress 0 {} --out {}", kObsfm,
                               BlockFlags(), Workspace("run").string()));
    if (run_.code != 0) return;
    off_ = Map("off", "--rolling-shutter off");
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  static fs::path Block() { return root_ / "block"; }
  static fs::path Workspace(const std::string& name) { return root_ / name; }
  static std::string BlockFlags() {
    const fs::path b = Block();
    return fmt::format(
        "--images {} --pos {} --rig {} --truth {} --truth-rig {}",
        (b / "images").string(), (b / "pos.csv").string(),
        (b / "rig.json").string(), (b / "truth.csv").string(),
        (b / "truth_rig.json").string());
  }
  // `map` of a copy of the run's database into its own folder.
  static CommandResult Map(const std::string& name, const std::string& flags) {
    const fs::path out = Workspace(name);
    fs::create_directories(out);
    fs::copy_file(Workspace("run") / "database.db", out / "database.db",
                  fs::copy_options::overwrite_existing);
    return RunCommand(fmt::format(
        "{} -v 0 map {} --database {} --out {} {}", kObsfm, BlockFlags(),
        (out / "database.db").string(), out.string(), flags));
  }
  static Json SummaryOf(const std::string& name) {
    return Json::parse(
        ReadFileBytes((Workspace(name) / "summary.json").string()));
  }

  static fs::path root_;
  static CommandResult render_, run_, off_;
};

fs::path RollingShutterE2eTest::root_;
CommandResult RollingShutterE2eTest::render_, RollingShutterE2eTest::run_,
    RollingShutterE2eTest::off_;

TEST_F(RollingShutterE2eTest, TheModelHalvesTheErrorAndFindsTheFocal) {
  ASSERT_EQ(render_.code, 0) << render_.out;
  ASSERT_EQ(run_.code, 0) << run_.out;
  ASSERT_EQ(off_.code, 0) << off_.out;
  const Json on = SummaryOf("run"), off = SummaryOf("off");
  EXPECT_EQ(on["images_oriented"], kImages);
  EXPECT_EQ(off["images_oriented"], kImages);
  EXPECT_EQ(on["rolling_shutter"]["mode"], "auto");
  EXPECT_TRUE(on["rolling_shutter"]["motion_held"].empty());
  EXPECT_EQ(off["rolling_shutter"]["mode"], "off");
  const Json& camera = on["calibration"][0];
  EXPECT_EQ(camera["readout_ms"], 45.0);
  EXPECT_EQ(camera["readout_source"], "rig");
  EXPECT_FALSE(off["calibration"][0].contains("readout_ms"));

  const double rmse_on = on["reprojection_rmse_px"].get<double>();
  const double rmse_off = off["reprojection_rmse_px"].get<double>();
  EXPECT_LE(rmse_on, 0.5 * rmse_off) << rmse_on << " " << rmse_off;
  const double focal_on = camera["focal_px"].get<double>();
  const double focal_off = off["calibration"][0]["focal_px"].get<double>();
  EXPECT_NEAR(focal_on, kTrueFocal, 0.01 * kTrueFocal);
  EXPECT_GT(std::abs(focal_off - kTrueFocal), std::abs(focal_on - kTrueFocal));
  // Centres within a GSD (0.117 m) of the truth: a turn-rate prior looser
  // than flights turn lets the turns take up pose error (twice that).
  EXPECT_LT(on["gt"]["position_rmse_m"].get<double>(), 0.117);
  EXPECT_LT(on["gt"]["position_rmse_m"].get<double>(),
            off["gt"]["position_rmse_m"].get<double>());
  EXPECT_LT(on["gt"]["rotation_rmse_deg"].get<double>(),
            off["gt"]["rotation_rmse_deg"].get<double>());
  EXPECT_FALSE(fs::exists(Workspace("off") / "sparse" / "rolling_shutter.txt"));
}

// Per image its true velocities (truth_motion.csv) and the model's
// (sparse/rolling_shutter.txt).
std::map<std::string, std::vector<double>> ReadMotions(const fs::path& path,
                                                       bool truth) {
  std::map<std::string, std::vector<double>> motions;
  std::istringstream lines(ReadFileBytes(path.string()));
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] == '#') continue;
    if (truth) std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    std::string id, name;
    double readout = 0;
    if (!truth) fields >> id;
    fields >> name;
    if (!truth) fields >> readout;
    std::vector<double> m(6);
    for (double& v : m) fields >> v;
    motions[name] = m;
  }
  return motions;
}

// The turn during the readout is what the images show best: its rates come
// back to about two hundredths of a radian a second.
TEST_F(RollingShutterE2eTest, TheImagesTurnRatesComeBack) {
  ASSERT_EQ(run_.code, 0) << run_.out;
  const auto truth = ReadMotions(Block() / "truth_motion.csv", true);
  const auto model =
      ReadMotions(Workspace("run") / "sparse" / "rolling_shutter.txt", false);
  ASSERT_EQ(model.size(), static_cast<size_t>(kImages));
  std::vector<double> errors, rates;
  for (const auto& [name, m] : model) {
    const std::vector<double>& t = truth.at(name);
    errors.push_back(std::hypot(m[0] - t[0], m[1] - t[1], m[2] - t[2]));
    rates.push_back(std::hypot(t[0], t[1], t[2]));
  }
  std::sort(errors.begin(), errors.end());
  std::sort(rates.begin(), rates.end());
  EXPECT_LT(errors[kImages / 2], 0.035);
  EXPECT_GT(rates[kImages / 2], 0.08);
}

TEST_F(RollingShutterE2eTest, TheGlobalMapperModelsItToo) {
  ASSERT_EQ(off_.code, 0) << off_.out;
  const CommandResult map = Map("global", "--mapper global");
  ASSERT_EQ(map.code, 0) << map.out;
  const Json s = SummaryOf("global"), off = SummaryOf("off");
  EXPECT_EQ(s["mapper_kind"], "global");
  EXPECT_EQ(s["images_oriented"], kImages);
  EXPECT_LE(s["reprojection_rmse_px"].get<double>(),
            0.5 * off["reprojection_rmse_px"].get<double>());
  EXPECT_NEAR(s["calibration"][0]["focal_px"].get<double>(), kTrueFocal,
              0.01 * kTrueFocal);
}

// --rolling-shutter on needs every camera's readout: a rig file without
// one is an error naming the rig file and camera before anything is
// extracted; `map` on a database without one names the camera too.
TEST_F(RollingShutterE2eTest, OnWithoutAReadoutNamesTheCamera) {
  ASSERT_EQ(render_.code, 0) << render_.out;
  const fs::path out = Workspace("no_readout");
  fs::create_directories(out);
  std::string rig = ReadFileBytes((Block() / "rig.json").string());
  const size_t key = rig.find("\"readout_ms\"");
  ASSERT_NE(key, std::string::npos);
  rig.replace(key, rig.find(',', key) - key + 1, "");
  WriteFileAtomically((out / "rig.json").string(), rig);
  const CommandResult r = RunCommand(fmt::format(
      "{} -v 0 run --progress 0 --images {} --pos {} --rig {} --out {} "
      "--rolling-shutter on",
      kObsfm, (Block() / "images").string(), (Block() / "pos.csv").string(),
      (out / "rig.json").string(), (out / "ws").string()));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find((out / "rig.json").string() +
                       ": --rolling-shutter on: camera \"N\" has no readout"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(out / "ws" / "database.db"));

  // The run's database without its readouts, mapped with on.
  ASSERT_EQ(run_.code, 0) << run_.out;
  const fs::path db = out / "database.db";
  fs::copy_file(Workspace("run") / "database.db", db);
  const CommandResult clear = RunCommand(
      "sqlite3 " + db.string() + " 'DELETE FROM obsfm_camera_readouts'");
  ASSERT_EQ(clear.code, 0) << clear.out;
  const CommandResult map = RunCommand(
      fmt::format("{} -v 0 map {} --database {} --out {} --rolling-shutter on",
                  kObsfm, BlockFlags(), db.string(), (out / "map").string()));
  EXPECT_EQ(map.code, 2) << map.out;
  EXPECT_NE(map.out.find("--rolling-shutter on: camera 1"), std::string::npos)
      << map.out;
  EXPECT_FALSE(fs::exists(out / "map" / "sparse"));
}

}  // namespace
}  // namespace obsfm
