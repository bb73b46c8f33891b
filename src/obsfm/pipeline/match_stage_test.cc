#include "obsfm/pipeline/match_stage.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "obsfm/pipeline/extract_stage.h"
#include "obsfm/util/error.h"
#include "obsfm/util/test_dir.h"

namespace fs = std::filesystem;

namespace obsfm {
namespace {

const std::string kImages =
    std::string(OBSFM_TEST_DATA_DIR) + "/brighton_beach/images";

class MatchStageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir_ / "images");
    for (const char* name :
         {"DJI_0018.JPG", "DJI_0019.JPG", "DJI_0020.JPG", "DJI_0030.JPG"}) {
      fs::copy(kImages + "/" + name, dir_ / "images" / name);
    }
    PriorsInput input;
    input.image_folder = (dir_ / "images").string();
    db_ = (dir_ / "database.db").string();
    ExtractFeatures(input, db_, {});
  }
  std::string WritePairs(const std::string& text) {
    const std::string path = (dir_ / "pairs.txt").string();
    std::ofstream(path) << text;
    return path;
  }
  ScopedTestDir dir_;
  std::string db_;
};

TEST_F(MatchStageTest, MatchesVerifiesAndResumes) {
  const std::string pairs = WritePairs(
      "# neighbours along the first line\n"
      "DJI_0018.JPG DJI_0019.JPG\n"
      "DJI_0019.JPG DJI_0020.JPG\n"
      "DJI_0020.JPG DJI_0019.JPG\n"  // the same pair again
      "\n"
      "DJI_0018.JPG DJI_0030.JPG\n");
  const MatchSummary s = MatchPairs(db_, pairs, {});
  EXPECT_EQ(s.pairs_total, 3u);
  EXPECT_EQ(s.pairs_matched, 3u);
  EXPECT_GE(s.pairs_verified, 2u);  // consecutive images overlap by ~80 %
  EXPECT_GT(s.inliers, 200u);
  {
    const Database db = Database::Open(db_);
    const int64_t a = db.ReadImage("DJI_0018.JPG")->image_id;
    const int64_t b = db.ReadImage("DJI_0019.JPG")->image_id;
    const TwoViewGeometry g = db.ReadTwoViewGeometry(a, b);
    EXPECT_GE(g.config, 2);
    EXPECT_GT(g.inlier_matches.size(), 100u);
    EXPECT_GE(db.ReadMatches(a, b).size(), g.inlier_matches.size());
    // Inliers satisfy the stored fundamental matrix (pixel coordinates).
    const FeatureKeypoints ka = db.ReadKeypoints(a), kb = db.ReadKeypoints(b);
    double worst = 0;
    if (g.config == 3) {
      for (const FeatureMatch& m : g.inlier_matches) {
        const Eigen::Vector3d x(ka[m.idx1].x, ka[m.idx1].y, 1);
        const Eigen::Vector3d y(kb[m.idx2].x, kb[m.idx2].y, 1);
        const Eigen::Vector3d line = g.F * x;
        worst = std::max(worst, std::abs(y.dot(line)) / line.head<2>().norm());
      }
      EXPECT_LT(worst, 4.5);
    }
  }
  const MatchSummary again = MatchPairs(db_, pairs, {});
  EXPECT_EQ(again.pairs_matched, 0u);
  EXPECT_EQ(again.pairs_already_done, 3u);
}

TEST_F(MatchStageTest, BadPairListsNameTheLine) {
  auto expect_error = [&](const std::string& text, int line,
                          const std::string& what) {
    const std::string path = WritePairs(text);
    try {
      MatchPairs(db_, path, {});
      FAIL() << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(e.message().find(what), std::string::npos) << e.what();
    }
  };
  expect_error("DJI_0018.JPG DJI_0019.JPG\nDJI_0018.JPG nope.jpg\n", 2,
               "image \"nope.jpg\" is not in the database");
  expect_error("DJI_0018.JPG\n", 1, "expected two image names");
  expect_error("a b c\n", 1, "expected two image names");
  expect_error("DJI_0018.JPG DJI_0018.JPG\n", 1, "with itself");
  // Nothing was matched on the way.
  EXPECT_EQ(Database::Open(db_).NumRows("two_view_geometries"), 0u);
}

}  // namespace
}  // namespace obsfm
