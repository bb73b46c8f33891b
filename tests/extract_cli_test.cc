// End-to-end tests of `obsfm extract` and `obsfm match`: a kill -9 in the
// middle leaves a database that opens and a rerun completes; COLMAP 3.8's
// mapper reconstructs from the features and verified matches obsfm writes.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <thread>

#include "obsfm/geometry/geodetic.h"
#include "obsfm/io/colmap_model.h"
#include "obsfm/io/database.h"
#include "obsfm/testing/test_dir.h"
#include "obsfm/util/text_file.h"
#include "test_command.h"

namespace fs = std::filesystem;

namespace {

const std::string kImages =
    std::string(OBSFM_TEST_DATA_DIR) + "/brighton_beach/images";

class ExtractCliTest : public ::testing::Test {
 protected:
  void SetUp() override { fs::copy(kImages, dir_ / "images"); }
  std::string Extract(const std::string& extra = "") const {
    return std::string(OBSFM_BINARY) + " -v 0 extract --images " +
           (dir_ / "images").string() + " --database " +
           (dir_ / "database.db").string() + " " + extra;
  }
  // obsfm pairs (`method_flag`: "" or "--method M"), extract and match into
  // dir_/database.db; false when a command fails.
  bool PairsExtractMatch(const std::string& method_flag) const {
    const std::string obsfm = std::string(OBSFM_BINARY) + " -v 0 ";
    return std::system((obsfm + "pairs --images " + (dir_ / "images").string() +
                        " " + method_flag + " --out " +
                        (dir_ / "pairs").string() + " > /dev/null")
                           .c_str()) == 0 &&
           std::system((Extract() + " > /dev/null").c_str()) == 0 &&
           std::system((obsfm + "match --database " +
                        (dir_ / "database.db").string() + " --pairs " +
                        (dir_ / "pairs" / "pairs.txt").string() +
                        " > /dev/null")
                           .c_str()) == 0;
  }
  // COLMAP's mapper on dir_/database.db into dir_/sparse, then its
  // model_analyzer's report of sparse/0 ("" when a command fails).
  std::string ColmapMapperReport() const {
    const std::string colmap = "QT_QPA_PLATFORM=offscreen colmap ";
    fs::create_directories(dir_ / "sparse");
    const std::string report = (dir_ / "analyzer.txt").string();
    if (std::system((colmap + "mapper --database_path " +
                     (dir_ / "database.db").string() + " --image_path " +
                     (dir_ / "images").string() + " --output_path " +
                     (dir_ / "sparse").string() + " > /dev/null 2>&1")
                        .c_str()) != 0 ||
        std::system((colmap + "model_analyzer --path " +
                     (dir_ / "sparse" / "0").string() + " > " + report +
                     " 2>&1")
                        .c_str()) != 0) {
      return "";
    }
    std::ifstream in(report);
    return std::string((std::istreambuf_iterator<char>(in)),
                       std::istreambuf_iterator<char>());
  }
  obsfm::ScopedTestDir dir_;
};

TEST_F(ExtractCliTest, SurvivesKillNine) {
  // A 3200 x 2400 image fourth in the order holds the extraction for about
  // a second after the first three commit: the kill lands while it runs.
  cv::Mat noise(2400, 3200, CV_8UC1);
  cv::randu(noise, 0, 255);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  ASSERT_TRUE(cv::imwrite((dir_ / "images" / "DJI_0020a.JPG").string(), noise));
  const std::string pid_file = (dir_ / "pid").string();
  ASSERT_EQ(std::system((Extract("--threads 1") +
                         " > /dev/null 2>&1 & echo $! > " + pid_file)
                            .c_str()),
            0);
  int pid = 0;
  std::ifstream(pid_file) >> pid;
  ASSERT_GT(pid, 0);
  // Wait until a few images are committed, then kill without warning.
  size_t done = 0;
  for (int i = 0; i < 600 && done < 3; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (!fs::exists(dir_ / "database.db")) continue;
    try {
      done = obsfm::Database::Open((dir_ / "database.db").string())
                 .NumRows("keypoints");
    } catch (const std::exception&) {
      // Busy while the writer commits: try again.
    }
  }
  ASSERT_EQ(::kill(pid, SIGKILL), 0) << "extract ended before the kill";
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ASSERT_GE(done, 3u);
  {
    const obsfm::Database db =
        obsfm::Database::Open((dir_ / "database.db").string());
    const size_t keypoints = db.NumRows("keypoints");
    EXPECT_EQ(keypoints,
              db.NumRows("descriptors"));  // one transaction an image
    EXPECT_LT(keypoints, 19u);
    EXPECT_EQ(db.NumRows("images"), 19u);
  }
  // The rerun does the rest and no more.
  const std::string log = (dir_ / "rerun.txt").string();
  ASSERT_EQ(std::system((Extract() + " > " + log).c_str()), 0);
  std::ifstream in(log);
  std::string first_line;
  std::getline(in, first_line);
  EXPECT_NE(first_line.find("images: 19 ("), std::string::npos) << first_line;
  EXPECT_EQ(first_line.find(" 0 already done"), std::string::npos)
      << first_line;
  const obsfm::Database db =
      obsfm::Database::Open((dir_ / "database.db").string());
  EXPECT_EQ(db.NumRows("keypoints"), 19u);
  EXPECT_EQ(db.NumRows("descriptors"), 19u);
}

// `obsfm match --backend vulkan|opencl` (lavapipe and PoCL here, a GPU
// where there is one) on the CPU's features: the raw matches and verified
// geometries of every pair are the CPU's. Lavapipe takes the first 12
// pairs only (it runs the kernel about 10x slower than PoCL).
TEST_F(ExtractCliTest, MatchOnEachBackendWritesTheCpusMatches) {
  ASSERT_TRUE(PairsExtractMatch(""));
  const std::string cpu_db = (dir_ / "database.db").string();
  const auto reference = obsfm::Database::Open(cpu_db);
  const fs::path all_pairs = dir_ / "pairs" / "pairs.txt";
  const fs::path first_pairs = dir_ / "first_pairs.txt";
  {
    std::ifstream in(all_pairs);
    std::ofstream out(first_pairs);
    std::string line;
    for (int k = 0; k < 12 && std::getline(in, line); ++k) out << line << "\n";
  }
  for (const std::string backend : {"vulkan", "opencl"}) {
    const std::string db = (dir_ / (backend + ".db")).string();
    fs::copy_file(cpu_db, db);
    obsfm::Database::Open(db).DeleteAllMatches();
    const bool software_vulkan =
        backend == "vulkan" &&
        obsfm::RunCommand(std::string(OBSFM_BINARY) + " devices")
                .out.find("llvmpipe") != std::string::npos;
    const fs::path pairs = software_vulkan ? first_pairs : all_pairs;
    const obsfm::CommandResult r = obsfm::RunCommand(
        std::string(OBSFM_BINARY) + " match --database " + db + " --pairs " +
        pairs.string() + " --backend " + backend);
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("backend " + backend), std::string::npos) << r.out;
    const auto gpu = obsfm::Database::Open(db);
    const auto gpu_verified = gpu.ReadVerifiedPairs();
    size_t compared = 0;
    for (const auto& a : reference.ReadVerifiedPairs()) {
      if (!gpu.HasTwoViewGeometry(a.image_id1, a.image_id2)) continue;
      ++compared;
      EXPECT_EQ(gpu.ReadMatches(a.image_id1, a.image_id2),
                reference.ReadMatches(a.image_id1, a.image_id2))
          << backend << " pair " << a.image_id1 << "-" << a.image_id2;
      const auto b = gpu.ReadTwoViewGeometry(a.image_id1, a.image_id2);
      EXPECT_EQ(b.config, a.config) << backend;
      EXPECT_EQ(b.inlier_matches, a.inlier_matches) << backend;
    }
    // Every pair the backend verified is one the CPU verified, and the
    // other way round for the pairs it matched.
    EXPECT_EQ(compared, gpu_verified.size()) << backend;
    EXPECT_GT(compared, software_vulkan ? 5u : 20u) << backend;
  }
}

// COLMAP's mapper on the sparse graph obsfm is made for (MST-Expansion
// pairs) and the camera model obsfm writes when no distortion is known
// (SIMPLE_RADIAL, as COLMAP's own extraction): every image in one model.
TEST_F(ExtractCliTest, ColmapMapsMstExpansionPairsFromOurDatabase) {
  if (std::system("command -v colmap > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "colmap is not installed (tools/setup.sh installs it)";
  }
  ASSERT_TRUE(PairsExtractMatch(""));  // MST-Expansion, the default
  const auto cameras =
      obsfm::Database::Open((dir_ / "database.db").string()).ReadCameras();
  ASSERT_EQ(cameras.size(), 1u);
  EXPECT_EQ(cameras[0].model, 2);  // SIMPLE_RADIAL
  const std::string text = ColmapMapperReport();
  EXPECT_FALSE(fs::exists(dir_ / "sparse" / "1"));  // one model
  EXPECT_NE(text.find("Registered images: 18"), std::string::npos) << text;
}

// obsfm pairs + extract + match, then COLMAP's mapper and obsfm map on the
// database.
TEST_F(ExtractCliTest, ObsfmAndColmapMappersReconstructFromOurDatabase) {
  if (std::system("command -v colmap > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "colmap is not installed (tools/setup.sh installs it)";
  }
  const std::string obsfm = std::string(OBSFM_BINARY) + " -v 0 ";
  ASSERT_TRUE(PairsExtractMatch("--method exhaustive"));
  const std::string db = (dir_ / "database.db").string();
  const std::string colmap = "QT_QPA_PLATFORM=offscreen colmap ";
  const std::string text = ColmapMapperReport();
  ASSERT_FALSE(text.empty());
  std::printf("%s", text.substr(text.find("Cameras")).c_str());
  EXPECT_NE(text.find("Registered images: 18"), std::string::npos) << text;

  // obsfm's own mapper on the same database: every image oriented at
  // sub-pixel RMSE, georeferenced to the EXIF GNSS, and a model COLMAP
  // reads, in the camera model asked for.
  const std::string out = (dir_ / "obsfm_map").string();
  ASSERT_EQ(std::system((obsfm + "map --database " + db + " --images " +
                         (dir_ / "images").string() + " --out " + out +
                         " --colmap-camera-model FULL_OPENCV > /dev/null")
                            .c_str()),
            0);
  EXPECT_NE(obsfm::ReadFileBytes(out + "/sparse/cameras.txt")
                .find("1 FULL_OPENCV 640 360 "),
            std::string::npos);
  std::ifstream summary_file(out + "/summary.json");
  const auto summary = nlohmann::json::parse(summary_file);
  EXPECT_EQ(summary["images_total"], 18);
  EXPECT_EQ(summary["images_oriented"], 18);
  EXPECT_LT(summary["reprojection_rmse_px"].get<double>(), 1.0);
  EXPECT_GT(summary["points"].get<int>(), 1000);
  EXPECT_TRUE(summary["georeferenced"].get<bool>());
  const std::string ours = (dir_ / "analyzer_obsfm.txt").string();
  ASSERT_EQ(std::system((colmap + "model_analyzer --path " + out +
                         "/sparse > " + ours + " 2>&1")
                            .c_str()),
            0);
  std::ifstream in2(ours);
  const std::string text2((std::istreambuf_iterator<char>(in2)),
                          std::istreambuf_iterator<char>());
  std::printf("obsfm map:\n%s", text2.substr(text2.find("Cameras")).c_str());
  EXPECT_NE(text2.find("Registered images: 18"), std::string::npos) << text2;

  // Ground control plumbing (CRS, frame, absolute BA, residuals): points of
  // the model itself, written as WGS84 GCPs with their observations, must
  // come back where they are (4 control, 8 check).
  const auto origin = summary["enu_origin_lat_lon"];
  const obsfm::LocalEnuFrame frame(origin[0].get<double>(),
                                   origin[1].get<double>());
  const obsfm::Reconstruction model =
      obsfm::ReadColmapTextModel(out + "/sparse");
  std::string gcp_text = "WGS84\n";
  int chosen = 0;
  for (const auto& [id, point] : model.points()) {
    if (point.track.size() < 4 || point.error > 0.3) continue;
    const Eigen::Vector3d llh = frame.ToGeodetic(point.xyz);
    for (const obsfm::TrackElement& e : point.track) {
      const obsfm::SfmImage& image = model.images.at(e.image_id);
      const Eigen::Vector2d& px = image.points2D[e.point2D_idx];
      gcp_text += fmt::format(
          "{:.10f} {:.10f} {:.4f} {} {} {} p{} {}\n", llh.y(), llh.x(), llh.z(),
          px.x(), px.y(), image.name, chosen, chosen < 4 ? "control" : "check");
    }
    if (++chosen == 12) break;
  }
  ASSERT_EQ(chosen, 12);
  const std::string gcp_path = (dir_ / "gcp_list.txt").string();
  std::ofstream(gcp_path) << gcp_text;
  const std::string out_gcp = (dir_ / "obsfm_map_gcp").string();
  ASSERT_EQ(std::system((obsfm + "map --database " + db + " --images " +
                         (dir_ / "images").string() + " --out " + out_gcp +
                         " --gcp " + gcp_path + " > /dev/null")
                            .c_str()),
            0);
  std::ifstream gcp_summary_file(out_gcp + "/summary.json");
  const auto gcp_summary = nlohmann::json::parse(gcp_summary_file);
  ASSERT_TRUE(gcp_summary.contains("gcp"));
  EXPECT_EQ(gcp_summary["gcp"]["check_used"], 8);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(gcp_summary["gcp"]["check_rmse_m"][k].get<double>(), 0.05);
  }
  // The model in the GCP file's CRS: a header, a column line, 18 cameras.
  std::ifstream crs_csv(out_gcp + "/georeferenced/cameras.csv");
  int crs_lines = 0;
  for (std::string line; std::getline(crs_csv, line);) ++crs_lines;
  EXPECT_EQ(crs_lines, 20);
  EXPECT_TRUE(fs::exists(out_gcp + "/georeferenced/points.ply"));
  // Bad GCP files: exit 2 and the file:line of the problem.
  const std::string bad = (dir_ / "bad_gcp.txt").string();
  const std::string log = (dir_ / "bad_gcp.log").string();
  auto map_with_gcps = [&](const std::string& gcp_text, int* exit_code) {
    std::ofstream(bad) << gcp_text;
    const int rc =
        std::system((obsfm + "map --database " + db + " --images " +
                     (dir_ / "images").string() + " --out " + out_gcp +
                     "_bad --gcp " + bad + " > " + log + " 2>&1")
                        .c_str());
    *exit_code = WEXITSTATUS(rc);
    std::ifstream in(log);
    return std::string((std::istreambuf_iterator<char>(in)),
                       std::istreambuf_iterator<char>());
  };
  int rc = 0;
  // An image the database does not have.
  const std::string unknown = map_with_gcps(
      "WGS84\n-91.99 46.84 200 10 10 nothere.jpg g1\n"
      "-91.99 46.84 200 700 10 DJI_0018.JPG g1\n",
      &rc);
  EXPECT_EQ(rc, 2);
  EXPECT_NE(unknown.find("bad_gcp.txt:2: image 'nothere.jpg' is not in the "
                         "database"),
            std::string::npos)
      << unknown;
  // A pixel outside the image (640 px wide).
  const std::string outside =
      map_with_gcps("WGS84\n-91.99 46.84 200 700 10 DJI_0018.JPG g1\n", &rc);
  EXPECT_EQ(rc, 2);
  EXPECT_NE(outside.find("bad_gcp.txt:2: pixel (700, 10) lies outside the "
                         "640x360 image DJI_0018.JPG"),
            std::string::npos)
      << outside;
  // Longitude and latitude swapped: no position on the Earth.
  const std::string swapped =
      map_with_gcps("WGS84\n46.84 -91.99 200 10 10 DJI_0018.JPG g1\n", &rc);
  EXPECT_EQ(rc, 2);
  EXPECT_NE(swapped.find("bad_gcp.txt:2: 46.84 -91.99 200 in WGS84 is no "
                         "position on the Earth"),
            std::string::npos)
      << swapped;
  // A degree of longitude east of the block (another CRS than the header
  // says): 76 km at 46.84 deg, give or take the block's own offset.
  const std::string far =
      map_with_gcps("WGS84\n-90.99 46.84 200 10 10 DJI_0018.JPG g1\n", &rc);
  EXPECT_EQ(rc, 2);
  std::smatch km;
  ASSERT_TRUE(std::regex_search(
      far, km,
      std::regex("bad_gcp.txt:2: -90.99 46.84 200 in WGS84 lies ([0-9]+) km "
                 "from the images' GNSS positions")))
      << far;
  EXPECT_NEAR(std::stoi(km[1]), 76, 3);
}

}  // namespace

namespace {

// `obsfm extract` into a database COLMAP's own extraction made: the images
// keep COLMAP's camera and features, no camera row is added, and the
// summary says the prior poses were not written (the report had "priors
// written" and an unused camera).
TEST_F(ExtractCliTest, IntoAColmapDatabaseAddsNoCameraAndWritesNoPriors) {
  if (std::system("command -v colmap > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "colmap is not installed (tools/setup.sh installs it)";
  }
  ASSERT_EQ(std::system(("QT_QPA_PLATFORM=offscreen colmap feature_extractor "
                         "--database_path " +
                         (dir_ / "database.db").string() + " --image_path " +
                         (dir_ / "images").string() +
                         " --ImageReader.single_camera 1 "
                         "--SiftExtraction.use_gpu 0 "
                         "--SiftExtraction.max_num_features 500 > /dev/null "
                         "2>&1")
                            .c_str()),
            0);
  const size_t cameras =
      obsfm::Database::Open((dir_ / "database.db").string()).NumRows("cameras");
  ASSERT_EQ(cameras, 1u);
  const std::string log = (dir_ / "extract.txt").string();
  ASSERT_EQ(std::system((Extract() + " > " + log + " 2>&1").c_str()), 0);
  std::ifstream in(log);
  const std::string out((std::istreambuf_iterator<char>(in)),
                        std::istreambuf_iterator<char>());
  EXPECT_NE(out.find("18 already done"), std::string::npos) << out;
  EXPECT_NE(out.find("priors not written (the images were in the database "
                     "already)"),
            std::string::npos)
      << out;
  EXPECT_EQ(
      obsfm::Database::Open((dir_ / "database.db").string()).NumRows("cameras"),
      cameras);
}

}  // namespace
