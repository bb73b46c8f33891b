#include "obsfm/pipeline/repair_stage.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "obsfm/testing/test_dir.h"

namespace obsfm {
namespace {

constexpr int kWidth = 640, kHeight = 480;
constexpr double kFocal = 500, kHeightM = 60, kSpacingM = 30;

std::string Name(int i) { return "img" + std::to_string(i) + ".jpg"; }

std::string Describe(const std::vector<WeakImage>& weak) {
  std::string s;
  for (const WeakImage& w : weak) s += w.name + ": " + w.reason + "\n";
  return s;
}

// A strip of nadir images 30 m apart at 60 m (footprints 77 m long: 61 %
// overlap with the next image, 22 % with the one after) over 3000 points
// with relief; each point has one random descriptor, seen with a little
// noise in every image that sees it, so matching finds the true
// correspondences and verification their epipolar geometry.
class RepairStageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db_path_ = (dir_ / "database.db").string();
    Database db = Database::Open(db_path_);
    DbCamera camera;
    camera.width = kWidth;
    camera.height = kHeight;
    camera.params = {
        kFocal, kFocal, kWidth / 2.0, kHeight / 2.0, 0, 0, 0, 0, 0, 0, 0, 0};
    camera.prior_focal_length = true;
    const int64_t camera_id = db.WriteCamera(camera);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> x(-45, 200), y(-30, 30), z(0, 8);
    std::uniform_real_distribution<double> unit(0, 1);
    std::uniform_int_distribution<int> noise(-1, 1);
    std::vector<Eigen::Vector3d> points(3000);
    std::vector<std::array<uint8_t, 128>> descriptors(points.size());
    for (size_t p = 0; p < points.size(); ++p) {
      points[p] = {x(rng), y(rng), z(rng)};
      // Unit length at COLMAP's scale of 512, as the matcher expects.
      Eigen::Matrix<double, 128, 1> d;
      for (int c = 0; c < 128; ++c) d[c] = unit(rng);
      d *= 512 / d.norm();
      for (int c = 0; c < 128; ++c) {
        descriptors[p][c] = static_cast<uint8_t>(std::lround(d[c]));
      }
    }
    // cam_from_world: x east, y south, z down.
    const Eigen::Matrix3d R = Eigen::Vector3d(1, -1, -1).asDiagonal();
    for (int i = 0; i < kImages; ++i) {
      DbImage image;
      image.name = Name(i);
      image.camera_id = camera_id;
      const Eigen::Vector3d centre(kSpacingM * i, 0, kHeightM);
      image.prior_t = centre;
      ids_[i] = db.WriteImage(image);
      FeatureKeypoints keypoints;
      std::vector<std::array<uint8_t, 128>> seen;
      for (size_t p = 0; p < points.size(); ++p) {
        const Eigen::Vector3d c = R * (points[p] - centre);
        const double u = kFocal * c.x() / c.z() + kWidth / 2.0;
        const double v = kFocal * c.y() / c.z() + kHeight / 2.0;
        if (u < 0 || v < 0 || u >= kWidth || v >= kHeight) continue;
        keypoints.push_back(FeatureKeypoint::FromScaleOrientation(
            static_cast<float>(u), static_cast<float>(v), 2, 0));
        std::array<uint8_t, 128> d = descriptors[p];
        for (uint8_t& b : d)
          b = static_cast<uint8_t>(std::clamp(b + noise(rng), 0, 255));
        seen.push_back(d);
      }
      FeatureDescriptors d(seen.size(), 128);
      for (size_t k = 0; k < seen.size(); ++k) {
        for (int c = 0; c < 128; ++c) d(k, c) = seen[k][c];
      }
      db.WriteKeypoints(ids_[i], keypoints);
      db.WriteDescriptors(ids_[i], d);
    }
  }

  void Match(const std::vector<std::pair<int, int>>& pairs) {
    Database db = Database::Open(db_path_);
    std::vector<std::pair<int64_t, int64_t>> ids;
    for (const auto& [a, b] : pairs) ids.push_back({ids_[a], ids_[b]});
    MatchStageOptions options;
    options.num_threads = 2;
    MatchPairList(db, ids, options);
  }

  uint64_t PairId(int a, int b) const {
    return Database::PairId(ids_.at(a), ids_.at(b));
  }

  static RepairOptions Options() {
    RepairOptions options;
    options.pairs_per_weak_image = 1;
    options.matching.num_threads = 2;
    return options;
  }

  static constexpr int kImages = 6;
  ScopedTestDir dir_;
  std::string db_path_;
  std::map<int, int64_t> ids_;
  // Reduced-TCN-like weights: neighbours 0.6, one image apart 0.3.
  std::vector<RepairCandidate> candidates_ = {
      {Name(0), Name(1), 0.6}, {Name(1), Name(2), 0.6},
      {Name(2), Name(3), 0.6}, {Name(3), Name(4), 0.6},
      {Name(4), Name(5), 0.6}, {Name(0), Name(2), 0.3},
      {Name(1), Name(3), 0.3}, {Name(2), Name(4), 0.3},
      {Name(3), Name(5), 0.3}};
};

TEST_F(RepairStageTest, TheEndsOfAChainAreWeakAndGetTheirStrongestCandidate) {
  Match({{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}});
  const Database db = Database::Open(db_path_);
  const std::vector<WeakImage> weak = FindWeakImages(db, Options());
  ASSERT_EQ(weak.size(), 2u) << Describe(weak);
  for (const WeakImage& w : weak) {
    EXPECT_TRUE(w.name == Name(0) || w.name == Name(5)) << w.name;
    EXPECT_EQ(w.verified_pairs, 1u);
    EXPECT_EQ(w.reason, "1 verified pair (< 2)");
    // About a fifth of the image's ~900 points are in its neighbour's
    // neighbour too: tracks of three images.
    EXPECT_GT(w.multiview_features, 100u);
    EXPECT_LT(w.multiview_features, 400u);
  }

  const RepairSummary s =
      RepairWeakImages(db_path_, candidates_, /*selected=*/{}, Options());
  EXPECT_TRUE(s.ran);
  EXPECT_EQ(s.pairs_before, 5u);
  EXPECT_EQ(s.budget, 10u);     // 2.5 * 6 - 5
  EXPECT_EQ(s.candidates, 4u);  // the pairs one image apart
  ASSERT_EQ(s.pairs.size(), 2u);
  EXPECT_EQ(s.pairs_added, 2u);
  std::set<std::pair<std::string, std::string>> added;
  for (const RepairedPair& p : s.pairs) {
    added.insert({p.name1, p.name2});
    EXPECT_TRUE(p.verified);
    EXPECT_GT(p.inliers, 100u);
    EXPECT_DOUBLE_EQ(p.weight, 0.3);
  }
  EXPECT_EQ(added, (std::set<std::pair<std::string, std::string>>{
                       {Name(0), Name(2)}, {Name(3), Name(5)}}));
  EXPECT_EQ(s.rounds, 1);
  EXPECT_EQ(s.still_weak, 0u);
  EXPECT_EQ(Database::Open(db_path_).NumRows("two_view_geometries"), 7u);

  // Again with the chain as the selection (a rerun of `run`): the repair
  // decides from the chain alone, so it finds the same weak images and
  // chooses the same two pairs, read back from the database, not matched
  // again; the mapper gets the chain and those two.
  std::set<uint64_t> chain;
  for (int i = 0; i + 1 < kImages; ++i) chain.insert(PairId(i, i + 1));
  const RepairSummary again =
      RepairWeakImages(db_path_, candidates_, chain, Options());
  EXPECT_EQ(again.weak_images.size(), s.weak_images.size());
  EXPECT_EQ(again.pairs_added, 2u);
  EXPECT_EQ(again.pairs_reused, 2u);
  std::set<std::pair<std::string, std::string>> again_added;
  for (const RepairedPair& p : again.pairs) {
    again_added.insert({p.name1, p.name2});
    EXPECT_NE(p.image, "");
    EXPECT_TRUE(p.verified);
  }
  EXPECT_EQ(again_added, added);
  std::set<uint64_t> used = chain;
  used.insert(PairId(0, 2));
  used.insert(PairId(3, 5));
  EXPECT_EQ(again.pair_ids, used);
  EXPECT_EQ(Database::Open(db_path_).NumRows("two_view_geometries"), 7u);
}

TEST_F(RepairStageTest, TheBudgetGoesToTheWeakestImageFirst) {
  // Image 5 has no pair at all, image 0 one: with room for one more pair
  // (6 images x 1.0 - 5), image 5 gets its strongest candidate.
  Match({{0, 1}, {1, 2}, {2, 3}, {3, 4}, {1, 3}});
  RepairOptions options = Options();
  options.max_pairs_per_image = 1.0;
  const RepairSummary s = RepairWeakImages(db_path_, candidates_, {}, options);
  ASSERT_FALSE(s.weak_images.empty());
  EXPECT_EQ(s.weak_images[0].name, Name(5));
  EXPECT_EQ(s.weak_images[0].verified_pairs, 0u);
  EXPECT_EQ(s.budget, 1u);
  ASSERT_EQ(s.pairs.size(), 1u);
  EXPECT_EQ(s.pairs[0].name1, Name(4));
  EXPECT_EQ(s.pairs[0].name2, Name(5));
  EXPECT_EQ(s.pairs[0].image, Name(5));
  // Image 5 has one pair now, image 0 still one: both weak.
  EXPECT_EQ(s.still_weak, 2u);
}

TEST_F(RepairStageTest, APairThatFailedVerificationMakesBothImagesWeak) {
  // Images 0 and 5 do not overlap: their pair fails verification.
  Match({{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}, {0, 2}, {3, 5}, {0, 5}});
  const Database db = Database::Open(db_path_);
  const std::vector<WeakImage> weak = FindWeakImages(db, Options());
  ASSERT_EQ(weak.size(), 2u);
  for (const WeakImage& w : weak) {
    EXPECT_TRUE(w.name == Name(0) || w.name == Name(5)) << w.name;
    EXPECT_EQ(w.failed_pairs, 1u);
    EXPECT_EQ(w.verified_pairs, 2u);
    EXPECT_EQ(w.reason, "1 pair failed verification");
  }
  RepairOptions lenient = Options();
  lenient.weak_on_failed_pair = false;
  EXPECT_TRUE(FindWeakImages(db, lenient).empty());
  // Every image has fewer than 10000 features in tracks of 3+ images.
  lenient.min_multiview_features = 10000;
  EXPECT_EQ(FindWeakImages(db, lenient).size(), 6u);
}

TEST_F(RepairStageTest, WithoutCandidatesNothingIsMatched) {
  Match({{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}});
  const RepairSummary s = RepairWeakImages(db_path_, {}, {}, Options());
  EXPECT_EQ(s.weak_images.size(), 2u);
  EXPECT_EQ(s.pairs_added, 0u);
  EXPECT_EQ(s.rounds, 0);
  EXPECT_EQ(s.still_weak, 2u);
}

TEST(RepairOptionsTest, CheckRefusesBadValues) {
  RepairOptions o;
  EXPECT_NO_THROW(o.Check());
  o.pairs_per_weak_image = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = RepairOptions();
  o.max_pairs_per_image = -1;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = RepairOptions();
  o.max_rounds = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace obsfm
