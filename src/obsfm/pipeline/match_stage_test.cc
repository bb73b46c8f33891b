#include "obsfm/pipeline/match_stage.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "obsfm/pipeline/extract_stage.h"
#include "obsfm/testing/test_dir.h"
#include "obsfm/util/error.h"

namespace fs = std::filesystem;

namespace obsfm {
namespace {

const std::string kImages =
    std::string(OBSFM_TEST_DATA_DIR) + "/brighton_beach/images";

// Residuals (pixels) of one match under the stored models: distance to the
// epipolar line of F, to that of E (normalised coordinates times the
// focal length), and the transfer error of H; infinite for a model not
// stored.
struct Residuals {
  double f = INFINITY, e = INFINITY, h = INFINITY;
};

Residuals ResidualsOf(const TwoViewGeometry& g, const CameraIntrinsics& c1,
                      const CameraIntrinsics& c2, const FeatureKeypoint& k1,
                      const FeatureKeypoint& k2) {
  Residuals r;
  const Eigen::Vector3d x1(k1.x, k1.y, 1), x2(k2.x, k2.y, 1);
  auto line_distance = [](const Eigen::Matrix3d& M, const Eigen::Vector3d& u,
                          const Eigen::Vector3d& v) {
    const Eigen::Vector3d line = M * u;
    return std::abs(v.dot(line)) / line.head<2>().norm();
  };
  if (!g.F.isZero()) r.f = line_distance(g.F, x1, x2);
  if (!g.E.isZero()) {
    const Eigen::Vector3d n1 = c1.PixelToRay({k1.x, k1.y});
    const Eigen::Vector3d n2 = c2.PixelToRay({k2.x, k2.y});
    r.e = line_distance(g.E, n1 / n1.z(), n2 / n2.z()) * c2.focal_px;
  }
  if (!g.H.isZero()) {
    const Eigen::Vector3d y = g.H * x1;
    r.h = (y.head<2>() / y.z() - x2.head<2>()).norm();
  }
  return r;
}

// Every inlier of a verified pair lies within the RANSAC threshold (4 px,
// 4.5 with the slack of Sampson vs line distance) of a stored model, and
// the model its configuration names explains (nearly) all of them:
// UNCALIBRATED all under F, CALIBRATED 95 % under E, PLANAR_OR_PANORAMIC
// half or more under H.
void ExpectInliersFitTheirModel(const Database& db, int64_t id1, int64_t id2) {
  const TwoViewGeometry g = db.ReadTwoViewGeometry(id1, id2);
  const FeatureKeypoints k1 = db.ReadKeypoints(id1), k2 = db.ReadKeypoints(id2);
  std::map<int64_t, CameraIntrinsics> cameras;
  for (const DbCamera& c : db.ReadCameras()) {
    cameras[c.camera_id] = IntrinsicsOf(c, db.path());
  }
  const CameraIntrinsics& c1 = cameras.at(db.ReadImages()[id1 - 1].camera_id);
  const CameraIntrinsics& c2 = cameras.at(db.ReadImages()[id2 - 1].camera_id);
  const double kMax = 4.5;
  size_t by_f = 0, by_e = 0, by_h = 0;
  for (const FeatureMatch& m : g.inlier_matches) {
    const Residuals r = ResidualsOf(g, c1, c2, k1.at(m.idx1), k2.at(m.idx2));
    EXPECT_LT(std::min({r.f, r.e, r.h}), kMax)
        << TwoViewConfigName(g.config) << " pair " << id1 << "-" << id2;
    by_f += r.f < kMax;
    by_e += r.e < kMax;
    by_h += r.h < kMax;
  }
  const double n = static_cast<double>(g.inlier_matches.size());
  switch (g.config) {
    case TwoViewConfig::kUncalibrated:
      EXPECT_EQ(by_f, g.inlier_matches.size());
      break;
    case TwoViewConfig::kCalibrated:
      EXPECT_GE(by_e, 0.95 * n);
      break;
    case TwoViewConfig::kPlanarOrPanoramic:
      EXPECT_GE(by_h, 0.5 * n);
      break;
    default:
      ADD_FAILURE() << "unexpected config " << TwoViewConfigName(g.config);
  }
}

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
  const Database db = Database::Open(db_);
  const int64_t a = db.ReadImage("DJI_0018.JPG")->image_id;
  const int64_t b = db.ReadImage("DJI_0019.JPG")->image_id;
  EXPECT_TRUE(IsUsableTwoViewConfig(db.ReadTwoViewGeometry(a, b).config));
  EXPECT_GT(db.ReadTwoViewGeometry(a, b).inlier_matches.size(), 100u);
  EXPECT_GE(db.ReadMatches(a, b).size(),
            db.ReadTwoViewGeometry(a, b).inlier_matches.size());
  size_t checked = 0;
  for (const VerifiedPair& pair : db.ReadVerifiedPairs()) {
    if (IsUsableTwoViewConfig(pair.config)) {
      ExpectInliersFitTheirModel(db, pair.image_id1, pair.image_id2);
      ++checked;
    }
  }
  EXPECT_EQ(checked, s.pairs_verified);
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
