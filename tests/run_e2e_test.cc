// End to end: `obsfm demo` renders a small five-camera oblique block (30
// images, 640 x 480) and runs the whole pipeline on the CPU; every image is
// oriented with sub-pixel RMSE and camera centres within a tolerance from
// the scene's ground sampling distance. Then `obsfm run` on the same
// workspace: resumption, --from, report.html in headless Chromium, and bad
// input.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <set>

#include "obsfm/io/database.h"
#include "obsfm/priors/rig.h"
#include "obsfm/util/text_file.h"
#include "test_command.h"

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace obsfm {
namespace {

const std::string kObsfm = OBSFM_BINARY;

class RunE2eTest : public ::testing::Test {
 protected:
  // One rendered block and run for the whole suite (the expensive part).
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / "obsfm_run_e2e";
    fs::remove_all(root_);
    demo_ = RunCommand(kObsfm +
                       " -v 0 demo --strips 2 --exposures 3 --width 640 "
                       "--height 480 --progress 0 --out " +
                       root_.string());
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  static fs::path Block() { return root_ / "block"; }
  static fs::path Workspace() { return root_ / "workspace"; }
  static Json Summary() {
    return Json::parse(ReadFileBytes((Workspace() / "summary.json").string()));
  }
  // `obsfm run` with the demo's inputs.
  static std::string RunArgs(const fs::path& images, const fs::path& out) {
    const fs::path b = Block();
    return fmt::format(
        "{} -v 0 run --progress 0 --images {} --pos {} --rig {} --gcp {} "
        "--truth {} --truth-rig {} --out {}",
        kObsfm, images.string(), (b / "pos.csv").string(),
        (b / "rig.json").string(), (b / "gcp_list.txt").string(),
        (b / "truth.csv").string(), (b / "truth_rig.json").string(),
        out.string());
  }

  static fs::path root_;
  static CommandResult demo_;
};

fs::path RunE2eTest::root_;
CommandResult RunE2eTest::demo_;

TEST_F(RunE2eTest, DemoOrientsEveryImageAccurately) {
  ASSERT_EQ(demo_.code, 0) << demo_.out;
  EXPECT_NE(demo_.out.find("images: 30 of 30 oriented"), std::string::npos)
      << demo_.out;
  EXPECT_NE(demo_.out.find("report.html"), std::string::npos);
  EXPECT_NE(ReadFileBytes((Workspace() / "report.html").string())
                .find("cpu 30 images"),
            std::string::npos);
  const Json s = Summary();
  // The keys of the spec.
  for (const char* key :
       {"images_total", "images_oriented", "points", "observations",
        "mean_track_length", "reprojection_rmse_px", "pairs_selected",
        "pairs_verified", "backend", "timings_s", "gcp", "gt"}) {
    EXPECT_TRUE(s.contains(key)) << key;
  }
  for (const char* stage : {"priors", "pairs", "extract", "match", "map"}) {
    EXPECT_TRUE(s["timings_s"].contains(stage)) << stage;
  }
  EXPECT_EQ(s["images_total"], 30);
  EXPECT_EQ(s["images_oriented"], 30);
  EXPECT_EQ(s["features_backend"], Json({{"cpu", 30}}));
  EXPECT_LT(s["reprojection_rmse_px"].get<double>(), 1.0);
  EXPECT_GT(s["points"].get<int>(), 3000);
  // Tolerance from the scene: two ground pixels of the nadir camera at the
  // flight height (the block is small, so focal length and height trade
  // off a little).
  const Rig truth = ReadRigFile((Block() / "truth_rig.json").string());
  const double flight_height = 120.0;  // SyntheticBlockOptions default
  const double gsd = flight_height / truth.cameras[0].intrinsics.focal_px;
  EXPECT_EQ(s["gt"]["images"], 30);
  EXPECT_LT(s["gt"]["position_rmse_m"].get<double>(), 2 * gsd)
      << "GSD " << gsd << " m";
  EXPECT_LT(s["gt"]["rotation_rmse_deg"].get<double>(), 0.5);
  // Check points measured by the images against their survey, within a
  // metre (the GNSS alone is off by more).
  EXPECT_GT(s["gcp"]["check_used"].get<int>(), 0);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(s["gcp"]["check_rmse_m"][k].get<double>(), 1.0);
  }
  // pairs.txt is a COLMAP pair list of the images.
  const TextFile pairs =
      TextFile::Read((Workspace() / "pairs" / "pairs.txt").string());
  EXPECT_EQ(pairs.lines.size(), s["pairs_selected"].get<size_t>());
  EXPECT_TRUE(
      std::regex_match(pairs.lines[0], std::regex(R"(s\S+\.jpg s\S+\.jpg)")));
}

// The global mapper on a copy of the demo's database (the same verified
// pairs; --no-repair: the run's repair pairs are in it): every image
// oriented, in the GNSS frame without a similarity, camera centres and
// rotations at least as close to the truth as the incremental run's (10 %
// and a centimetre / a hundredth of a degree for ties).
TEST_F(RunE2eTest, GlobalMapperOrientsTheBlockAsWellAsIncremental) {
  ASSERT_EQ(demo_.code, 0) << demo_.out;
  const Json incremental = Summary();
  const fs::path out = root_ / "global";
  fs::create_directories(out);
  fs::copy_file(Workspace() / "database.db", out / "database.db",
                fs::copy_options::overwrite_existing);
  const fs::path b = Block();
  const auto mapped = RunCommand(fmt::format(
      "{} -v 0 map --mapper global --no-repair --database {} --images {} "
      "--pos {} --rig {} --gcp {} --truth {} --truth-rig {} --out {}",
      kObsfm, (out / "database.db").string(), (b / "images").string(),
      (b / "pos.csv").string(), (b / "rig.json").string(),
      (b / "gcp_list.txt").string(), (b / "truth.csv").string(),
      (b / "truth_rig.json").string(), out.string()));
  ASSERT_EQ(mapped.code, 0) << mapped.out;
  const Json global =
      Json::parse(ReadFileBytes((out / "summary.json").string()));
  EXPECT_EQ(incremental["mapper_kind"], "incremental");
  EXPECT_EQ(global["mapper_kind"], "global");
  EXPECT_TRUE(global["global_mapper"]["rotations_from_priors"].get<bool>());
  EXPECT_EQ(global["images_oriented"], 30) << global["unregistered"].dump();
  EXPECT_LT(global["reprojection_rmse_px"].get<double>(), 1.0);
  const double position = global["gt"]["position_rmse_m"];
  const double rotation = global["gt"]["rotation_rmse_deg"];
  std::printf("global %.4f m %.4f deg, incremental %.4f m %.4f deg\n", position,
              rotation, incremental["gt"]["position_rmse_m"].get<double>(),
              incremental["gt"]["rotation_rmse_deg"].get<double>());
  EXPECT_LE(position,
            1.1 * incremental["gt"]["position_rmse_m"].get<double>() + 0.01);
  EXPECT_LE(rotation,
            1.1 * incremental["gt"]["rotation_rmse_deg"].get<double>() + 0.01);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(global["gcp"]["check_rmse_m"][k].get<double>(), 1.0);
  }
}

// GNSS priors that fix no scale (the demo's database with every image's
// prior at the first one's, as a receiver without a fix writes them):
// the global mapper cannot position by them, so the block is mapped
// incrementally; the similarity refuses them, and the model stays in its
// own frame with every image oriented, as close to the truth (after a
// similarity) as the demo's run.
TEST_F(RunE2eTest, GnssAtOnePositionIsMappedIncrementallyInItsOwnFrame) {
  ASSERT_EQ(demo_.code, 0) << demo_.out;
  const fs::path out = root_ / "one_position";
  fs::create_directories(out);
  const fs::path db = out / "database.db";
  fs::copy_file(Workspace() / "database.db", db,
                fs::copy_options::overwrite_existing);
  const auto spoilt = RunCommand(
      "sqlite3 " + db.string() +
      " 'UPDATE images SET (prior_tx, prior_ty, prior_tz) = (SELECT "
      "prior_tx, prior_ty, prior_tz FROM images ORDER BY image_id LIMIT 1)'");
  ASSERT_EQ(spoilt.code, 0) << spoilt.out;
  const fs::path b = Block();
  const auto mapped = RunCommand(fmt::format(
      "{} -v 0 map --mapper global --no-repair --database {} --images {} "
      "--pos {} --rig {} --truth {} --truth-rig {} --out {}",
      kObsfm, db.string(), (b / "images").string(), (b / "pos.csv").string(),
      (b / "rig.json").string(), (b / "truth.csv").string(),
      (b / "truth_rig.json").string(), out.string()));
  ASSERT_EQ(mapped.code, 0) << mapped.out;
  EXPECT_NE(mapped.out.find("mapped incrementally"), std::string::npos)
      << mapped.out;
  const Json s = Json::parse(ReadFileBytes((out / "summary.json").string()));
  EXPECT_EQ(s["mapper_kind"], "incremental");
  EXPECT_EQ(s["images_oriented"], 30) << s["unregistered"].dump();
  EXPECT_FALSE(s["georeferenced"].get<bool>());
  EXPECT_NE(s["gnss"]["failure"].get<std::string>().find("fix no scale"),
            std::string::npos);
  EXPECT_LT(s["gt"]["rotation_rmse_deg"].get<double>(),
            1.5 * Summary()["gt"]["rotation_rmse_deg"].get<double>() + 0.01);
}

// The GPU backends (lavapipe and PoCL on CPU-only machines: SIFT and
// matching) orient the block as the CPU path does: the same pairs
// verified, the same images, the reprojection RMSE within 5 %, every
// image's features from the backend asked for, matching on it too.
TEST_F(RunE2eTest, GpuBackendsOrientTheBlockAsTheCpuPathDoes) {
  ASSERT_EQ(demo_.code, 0) << demo_.out;
  const Json cpu = Summary();
  for (const std::string backend : {"vulkan", "opencl"}) {
    const fs::path out = root_ / ("backend_" + backend);
    const CommandResult r =
        RunCommand(RunArgs(Block() / "images", out) + " --backend " + backend);
    ASSERT_EQ(r.code, 0) << r.out;
    const Json s = Json::parse(ReadFileBytes((out / "summary.json").string()));
    EXPECT_EQ(s["backend"], backend);
    EXPECT_EQ(s["pairs_verified"], cpu["pairs_verified"]) << backend;
    EXPECT_EQ(s["images_oriented"], cpu["images_oriented"]) << backend;
    const double rmse = s["reprojection_rmse_px"].get<double>();
    const double cpu_rmse = cpu["reprojection_rmse_px"].get<double>();
    EXPECT_NEAR(rmse, cpu_rmse, 0.05 * cpu_rmse) << backend;
    // The spec's key: backend -> images whose features it produced.
    EXPECT_EQ(s["features_backend"], Json({{backend, 30}})) << s.dump();
    EXPECT_TRUE(s["features_cpu_fallback"].empty());
    fs::remove_all(out);
  }
}

TEST_F(RunE2eTest, RerunSkipsFinishedStagesAndFromRedoes) {
  ASSERT_EQ(demo_.code, 0) << demo_.out;
  const int points = Summary()["points"];
  const auto rerun = RunCommand(RunArgs(Block() / "images", Workspace()));
  ASSERT_EQ(rerun.code, 0) << rerun.out;
  EXPECT_NE(rerun.out.find("done before (skipped): pairs, extract, match, map"),
            std::string::npos)
      << rerun.out;
  EXPECT_EQ(Summary()["points"], points);

  const auto from =
      RunCommand(RunArgs(Block() / "images", Workspace()) + " --from map");
  ASSERT_EQ(from.code, 0) << from.out;
  EXPECT_NE(from.out.find("done before (skipped): pairs, extract, match\n"),
            std::string::npos)
      << from.out;
  EXPECT_EQ(Summary()["images_oriented"], 30);

  // Other self-calibration settings redo the map stage, and so does going
  // back to the defaults.
  for (const std::string extra : {" --max-focal-change 0.2", ""}) {
    const auto changed =
        RunCommand(RunArgs(Block() / "images", Workspace()) + extra);
    ASSERT_EQ(changed.code, 0) << changed.out;
    EXPECT_NE(
        changed.out.find("done before (skipped): pairs, extract, match\n"),
        std::string::npos)
        << extra << "\n"
        << changed.out;
  }
}

// Another --method redoes from pairs, keeps the features (extraction and
// matching resume) and drops only the matches of pairs no longer selected.
TEST_F(RunE2eTest, AnotherMethodKeepsFeaturesAndDropsUnselectedPairs) {
  ASSERT_EQ(demo_.code, 0) << demo_.out;
  const fs::path ws = root_ / "method_ws";
  fs::remove_all(ws);
  fs::copy(Workspace(), ws, fs::copy_options::recursive);
  // The MST is a subset of MST-Expansion's pairs: some are dropped.
  const auto r = RunCommand(RunArgs(Block() / "images", ws) + " --method mst");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("pair method mst-expansion -> mst: redoing from pairs"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(std::regex_search(
      r.out, std::regex("[1-9][0-9]* matched pairs are no longer selected")))
      << r.out;
  EXPECT_EQ(r.out.find("database.db"), std::string::npos) << r.out;
  const Database db = Database::Open((ws / "database.db").string());
  for (const DbImage& image : db.ReadImages()) {
    EXPECT_TRUE(db.HasKeypoints(image.image_id)) << image.name;
  }
  // Exactly the new selection's pairs and those the repair added for its
  // weak images (a spanning tree leaves many) are in the database.
  auto read_list = [&](const fs::path& path) {
    std::ifstream list(path);
    std::set<uint64_t> pairs;
    for (std::string a, b; list >> a >> b;) {
      pairs.insert(Database::PairId(db.ReadImage(a)->image_id,
                                    db.ReadImage(b)->image_id));
    }
    return pairs;
  };
  const std::set<uint64_t> selected = read_list(ws / "pairs" / "pairs.txt");
  const std::set<uint64_t> repaired = read_list(ws / "pairs" / "repaired.txt");
  const Json s = Json::parse(ReadFileBytes((ws / "summary.json").string()));
  EXPECT_EQ(s["pairs_repaired"].get<size_t>(), repaired.size());
  EXPECT_GT(repaired.size(), 0u);
  EXPECT_LE(selected.size() + repaired.size(), 75u);  // 2.5 per image
  EXPECT_EQ(db.NumRows("two_view_geometries"),
            selected.size() + repaired.size());
  for (const VerifiedPair& pair : db.ReadVerifiedPairs()) {
    const uint64_t id = Database::PairId(pair.image_id1, pair.image_id2);
    EXPECT_TRUE(selected.count(id) != repaired.count(id));
  }
  EXPECT_EQ(s["method"], "mst");
  // Extraction was skipped: which backend made the features is still known.
  EXPECT_EQ(s["features_backend"], Json({{"cpu", 30}}));
  // A spanning tree alone may lose an image or two (as in the paper).
  EXPECT_GE(s["images_oriented"].get<int>(), 25);
}

TEST_F(RunE2eTest, ReportDrawsEveryFigureInHeadlessChromium) {
  ASSERT_EQ(demo_.code, 0) << demo_.out;
  if (RunCommand("command -v chromium").code != 0) {
    GTEST_SKIP() << "chromium is not installed (tools/setup.sh installs it)";
  }
  const std::string url = "file://" + (Workspace() / "report.html").string();
  const std::string chromium =
      "chromium --headless --no-sandbox --disable-gpu --hide-scrollbars "
      "--window-size=1100,7000 --enable-logging=stderr --v=0 ";
  const auto dom = RunCommand(chromium + "--dump-dom " + url);
  ASSERT_EQ(dom.code, 0) << dom.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      dom.out, m, std::regex(R"re(data-figures="(\d+)/(\d+)")re")))
      << dom.out.substr(0, 2000);
  EXPECT_EQ(m[1], m[2]) << "figures drawn / figures";
  // Summary, times, footprints, graph, matrix, residuals, top view, GCPs.
  EXPECT_EQ(std::stoi(m[2]), 7);
  EXPECT_NE(dom.out.find("data-errors=\"\""), std::string::npos);
  // No console message at all (the page logs only its errors).
  EXPECT_EQ(dom.out.find(":CONSOLE"), std::string::npos);
  ASSERT_TRUE(
      std::regex_search(dom.out, m, std::regex(R"re(data-rects="([^"]*)")re")));
  const std::string rects = m[1];

  // Every figure's box in a screenshot has content (not one flat colour).
  const fs::path png = root_ / "report.png";
  const auto shot =
      RunCommand(chromium + "--screenshot=" + png.string() + " " + url);
  ASSERT_EQ(shot.code, 0) << shot.out;
  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(image.empty());
  const std::regex one(R"re(([\w-]+):(\d+),(\d+),(\d+),(\d+))re");
  int checked = 0;
  for (auto it = std::sregex_iterator(rects.begin(), rects.end(), one);
       it != std::sregex_iterator(); ++it) {
    const std::smatch& r = *it;
    cv::Rect box(std::stoi(r[2]), std::stoi(r[3]), std::stoi(r[4]),
                 std::stoi(r[5]));
    box &= cv::Rect(0, 0, image.cols, image.rows);
    ASSERT_GT(box.area(), 100) << r[1] << " is outside the screenshot";
    cv::Scalar mean, stddev;
    cv::meanStdDev(image(box), mean, stddev);
    EXPECT_GT(stddev[0], 3.0) << r[1] << " looks blank";
    ++checked;
  }
  EXPECT_EQ(checked, 7);
}

TEST_F(RunE2eTest, BadInputIsReportedAndTheRestGoesOn) {
  ASSERT_EQ(demo_.code, 0) << demo_.out;
  const fs::path images = root_ / "bad_images";
  fs::remove_all(images);
  fs::copy(Block() / "images", images);
  // A file that is no image, a corrupt JPEG, an image the POS file lacks, a
  // POS row whose image is gone.
  std::ofstream(images / "notes.txt") << "flight notes\n";
  const std::string corrupt = "s000_00001_N.jpg";
  fs::resize_file(images / corrupt, 600);
  fs::copy_file(images / "s000_00000_N.jpg", images / "extra.jpg");
  fs::remove(images / "s001_00002_R.jpg");
  const fs::path out = root_ / "bad_workspace";
  const auto r = RunCommand(RunArgs(images, out));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("notes.txt"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("extra.jpg"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(corrupt), std::string::npos) << r.out;
  EXPECT_TRUE(std::regex_search(
      r.out, std::regex(R"(pos\.csv:\d+: image "s001_00002_R\.jpg" is not)")))
      << r.out;
  const Json s = Json::parse(ReadFileBytes((out / "summary.json").string()));
  EXPECT_EQ(s["images_total"], 29);
  EXPECT_GE(s["images_oriented"].get<int>(), 27);

  // An empty folder.
  fs::create_directories(root_ / "empty");
  const auto empty = RunCommand(RunArgs(root_ / "empty", root_ / "ws_empty"));
  EXPECT_EQ(empty.code, 2) << empty.out;
  EXPECT_NE(empty.out.find("error: " + (root_ / "empty").string() +
                           ": the image folder is empty"),
            std::string::npos)
      << empty.out;

  // A workspace of another dataset is not touched.
  const auto before = fs::last_write_time(Workspace() / "summary.json");
  const auto other = RunCommand(RunArgs(images, Workspace()));
  EXPECT_EQ(other.code, 2) << other.out;
  EXPECT_NE(other.out.find("made from other inputs"), std::string::npos)
      << other.out;
  EXPECT_EQ(fs::last_write_time(Workspace() / "summary.json"), before);

  // A folder with other content is not a workspace.
  fs::create_directories(root_ / "not_ws");
  std::ofstream(root_ / "not_ws" / "thesis.tex") << "\\documentclass{book}\n";
  const auto not_ws = RunCommand(RunArgs(Block() / "images", root_ / "not_ws"));
  EXPECT_EQ(not_ws.code, 2) << not_ws.out;
  EXPECT_NE(not_ws.out.find("not an obsfm workspace"), std::string::npos)
      << not_ws.out;
  EXPECT_TRUE(fs::exists(root_ / "not_ws" / "thesis.tex"));
}

TEST_F(RunE2eTest, WithoutPriorsEveryPairIsMatchedUpToALimit) {
  ASSERT_EQ(demo_.code, 0) << demo_.out;
  // The rendered JPEGs carry no GPS: without a POS file there are no priors.
  const fs::path images = root_ / "nadir_images";
  fs::create_directories(images);
  for (const auto& entry : fs::directory_iterator(Block() / "images")) {
    if (entry.path().filename().string().ends_with("_N.jpg")) {
      fs::copy_file(entry.path(), images / entry.path().filename());
    }
  }
  const std::string base =
      fmt::format("{} -v 0 run --progress 0 --images {} --rig {} ", kObsfm,
                  images.string(), (Block() / "rig.json").string());
  const auto limited =
      RunCommand(base + "--max-images-without-priors 5 --out " +
                 (root_ / "ws_limit").string());
  EXPECT_EQ(limited.code, 2) << limited.out;
  EXPECT_NE(limited.out.find("6 images without GNSS priors: matching every "
                             "pair is limited to 5 images"),
            std::string::npos)
      << limited.out;

  const fs::path out = root_ / "ws_no_priors";
  const auto r = RunCommand(base + "--out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("no priors, every pair is matched"), std::string::npos)
      << r.out;
  const Json pairs =
      Json::parse(ReadFileBytes((out / "pairs" / "pairs.json").string()));
  EXPECT_EQ(pairs["method"], "exhaustive");
  EXPECT_EQ(pairs["pairs"], 15);  // 6 choose 2
  const Json s = Json::parse(ReadFileBytes((out / "summary.json").string()));
  EXPECT_EQ(s["images_oriented"], 6);
  EXPECT_FALSE(s["georeferenced"].get<bool>());
}

// `obsfm eval` on the demo's block: MST-Expansion matches far fewer pairs
// than the Full-TCN and still orients every image; eval.html draws.
TEST_F(RunE2eTest, EvalComparesMethods) {
  ASSERT_EQ(demo_.code, 0) << demo_.out;
  const fs::path out = root_ / "eval";
  fs::create_directories(out);
  fs::copy(Block(), out / "block", fs::copy_options::recursive);
  const auto r = RunCommand(
      kObsfm + " -v 0 eval --progress 0 --methods full-tcn mst-expansion " +
      "--out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const Json j = Json::parse(ReadFileBytes((out / "eval.json").string()));
  EXPECT_EQ(j["images"], 30);  // the demo's block, not a new default one
  ASSERT_EQ(j["methods"].size(), 2u);
  const Json& full = j["methods"][0];
  const Json& mst_expansion = j["methods"][1];
  EXPECT_EQ(full["label"], "full-tcn");
  EXPECT_EQ(mst_expansion["label"], "mst-expansion");
  EXPECT_LT(mst_expansion["pairs"].get<int>(), full["pairs"].get<int>());
  EXPECT_EQ(j["union_pairs"], full["pairs"]);  // MST-Expansion is a subset
  // Each method's matching time is the sum of the recorded times of its own
  // pairs (runs/<method>/pairs/pairs.txt), recomputed here from
  // pair_seconds.json and the database's image ids.
  const Json seconds =
      Json::parse(ReadFileBytes((out / "pair_seconds.json").string()));
  const Database db = Database::Open((out / "database.db").string());
  for (const Json* m : {&full, &mst_expansion}) {
    const std::string label = (*m)["label"].get<std::string>();
    std::ifstream list(out / "runs" / label / "pairs" / "pairs.txt");
    std::string a, b;
    double sum = 0;
    int listed = 0;
    while (list >> a >> b) {
      const uint64_t id = Database::PairId(db.ReadImage(a)->image_id,
                                           db.ReadImage(b)->image_id);
      ASSERT_TRUE(seconds.contains(std::to_string(id))) << a << " " << b;
      sum += seconds[std::to_string(id)].get<double>();
      ++listed;
    }
    EXPECT_EQ(listed, (*m)["pairs"].get<int>()) << label;
    EXPECT_NEAR((*m)["match_time_s"].get<double>(), sum, 1e-9 + 1e-9 * sum)
        << label;
    EXPECT_LE((*m)["pairs_verified"].get<int>(), listed) << label;
    EXPECT_EQ((*m)["images_oriented"], 30) << (*m)["label"];
    EXPECT_LT((*m)["reprojection_rmse_px"].get<double>(), 1.0);
    EXPECT_TRUE((*m).contains("gt"));
    EXPECT_TRUE(fs::exists(out / "runs" / (*m)["label"].get<std::string>() /
                           "report.html"));
  }
  // A rerun reuses the features, matches and pair times.
  const auto again = RunCommand(
      kObsfm + " -v 0 eval --progress 0 --methods mst-expansion --out " +
      out.string());
  ASSERT_EQ(again.code, 0) << again.out;
  const Json j2 = Json::parse(ReadFileBytes((out / "eval.json").string()));
  ASSERT_EQ(j2["methods"].size(), 1u);
  EXPECT_EQ(j2["methods"][0]["match_time_s"], mst_expansion["match_time_s"]);
  if (RunCommand("command -v chromium").code == 0) {
    const auto dom = RunCommand(
        "chromium --headless --no-sandbox --disable-gpu --dump-dom file://" +
        (out / "eval.html").string());
    EXPECT_NE(dom.out.find("data-figures=\"4/4\""), std::string::npos)
        << dom.out.substr(0, 1000);
    EXPECT_NE(dom.out.find("data-errors=\"\""), std::string::npos);
  }
}

}  // namespace
}  // namespace obsfm
