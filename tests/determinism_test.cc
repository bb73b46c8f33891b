// The same inputs and options give the same model: `obsfm run` twice on one
// rendered block, on two threads, writes the same bytes into sparse/ and
// the same summary.json, times aside. The block is one whose map stage
// repairs weak images (matching more pairs in the process), so that the
// adjustments and the points' colours are computed after other work has
// shaped the heap.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "obsfm/io/colmap_model.h"
#include "obsfm/util/text_file.h"
#include "summary_compare.h"
#include "test_command.h"

namespace fs = std::filesystem;

namespace obsfm {
namespace {

const std::string kObsfm = OBSFM_BINARY;

// Where two files first differ ("" when they are the same bytes).
std::string FirstDifference(const fs::path& a, const fs::path& b) {
  const std::string x = ReadFileBytes(a.string()),
                    y = ReadFileBytes(b.string());
  if (x == y) return "";
  size_t i = 0;
  while (i < x.size() && i < y.size() && x[i] == y[i]) ++i;
  return fmt::format("{} and {} differ from byte {} (of {} and {})", a.string(),
                     b.string(), i, x.size(), y.size());
}

class Determinism : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() /
            fmt::format("obsfm_determinism_{}", getpid());
    fs::remove_all(root_);
    const CommandResult demo = RunCommand(
        kObsfm +
        " -v 0 demo --strips 2 --exposures 4 --width 640 --height 427 "
        "--threads 2 --progress 0 --out " +
        root_.string());
    ASSERT_EQ(demo.code, 0) << demo.out;
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  static CommandResult Run(const std::string& name, int threads = 2) {
    const fs::path b = root_ / "block";
    return RunCommand(fmt::format(
        "{} -v 0 run --progress 0 --threads {} --images {} --pos {} --rig {} "
        "--gcp {} --out {}",
        kObsfm, threads, (b / "images").string(), (b / "pos.csv").string(),
        (b / "rig.json").string(), (b / "gcp_list.txt").string(),
        (root_ / name).string()));
  }

  // Run(name, threads) unless an earlier test ran it.
  static CommandResult RunOnce(const std::string& name, int threads) {
    if (fs::exists(root_ / name / "summary.json")) return {0, ""};
    return Run(name, threads);
  }

  static nlohmann::json Summary(const std::string& name) {
    return nlohmann::json::parse(
        ReadFileBytes((root_ / name / "summary.json").string()));
  }

  static fs::path root_;
};

fs::path Determinism::root_;

TEST_F(Determinism, TwoRunsWriteTheSameModel) {
  const CommandResult first = RunOnce("first", 2), second = Run("second");
  ASSERT_EQ(first.code, 0) << first.out;
  ASSERT_EQ(second.code, 0) << second.out;
  const nlohmann::json summary = Summary("first");
  // The block is one the repair works on.
  ASSERT_GT(summary["repair"]["pairs_added"].get<int>(), 0) << summary.dump();
  for (const char* file :
       {"cameras.txt", "images.txt", "points3D.txt", "cameras.bin",
        "images.bin", "points3D.bin", "points.ply"}) {
    EXPECT_EQ(FirstDifference(root_ / "first" / "sparse" / file,
                              root_ / "second" / "sparse" / file),
              "");
  }
  // Every number of the summary the same, bit for bit.
  EXPECT_EQ(Comparable(summary).dump(), Comparable(Summary("second")).dump());
}

// One thread against two: the same images and numbers. (Adjustments of
// 2 000 000 residuals or more run Ceres on several threads, which sums in
// another order; this block's are smaller, so it must agree bit for bit.)
TEST_F(Determinism, OneThreadGivesTheModelOfTwo) {
  const CommandResult one = Run("one_thread", 1), two = RunOnce("first", 2);
  ASSERT_EQ(one.code, 0) << one.out;
  ASSERT_EQ(two.code, 0) << two.out;
  const nlohmann::json a = Comparable(Summary("one_thread"));
  const nlohmann::json b = Comparable(Summary("first"));
  EXPECT_EQ(a["images_oriented"], b["images_oriented"]);
  EXPECT_EQ(a["unregistered"], b["unregistered"]);
  EXPECT_EQ(a["points"], b["points"]);
  for (const char* key : {"reprojection_rmse_px", "mean_track_length"}) {
    const double x = a[key].get<double>(), y = b[key].get<double>();
    EXPECT_LE(std::abs(x - y), 1e-6 * std::max(1.0, std::abs(y))) << key;
  }
  EXPECT_EQ(Difference(a, b, ""), "");
}

// Each point's colour is the mean (rounded) of the pixels under its
// observations in the images: the model's own data, worked out here.
TEST_F(Determinism, EachPointHasTheMeanColourOfItsObservations) {
  const fs::path workspace = root_ / "workspace";
  const Reconstruction model =
      ReadColmapTextModel((workspace / "sparse").string());
  std::map<int64_t, cv::Mat> images;
  for (const auto& [id, image] : model.images) {
    if (!image.registered) continue;
    images[id] = cv::imread((root_ / "block" / "images" / image.name).string(),
                            cv::IMREAD_COLOR);
    ASSERT_FALSE(images[id].empty()) << image.name;
  }
  size_t wrong = 0;
  for (const auto& [pid, point] : model.points()) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const TrackElement& e : point.track) {
      const Eigen::Vector2d& xy =
          model.images.at(e.image_id).points2D.at(e.point2D_idx);
      const cv::Mat& bgr = images.at(e.image_id);
      const cv::Vec3b c =
          bgr.at<cv::Vec3b>(std::clamp(int(xy.y()), 0, bgr.rows - 1),
                            std::clamp(int(xy.x()), 0, bgr.cols - 1));
      sum += Eigen::Vector3d(c[2], c[1], c[0]);
    }
    const Eigen::Vector3d mean = sum / point.track.size();
    for (int k = 0; k < 3; ++k) {
      if (point.color[k] != std::lround(mean[k])) {
        ++wrong;
        break;
      }
    }
  }
  EXPECT_EQ(wrong, 0u) << "of " << model.points().size() << " points";
}

}  // namespace
}  // namespace obsfm
