#include "obsfm/feature/sift.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "obsfm/io/database.h"

namespace obsfm {
namespace {

const std::string kImage =
    std::string(OBSFM_TEST_DATA_DIR) + "/brighton_beach/images/DJI_0018.JPG";

struct Features {
  FeatureKeypoints keypoints;
  FeatureDescriptors descriptors;
};

Features Extract(const cv::Mat& grey, SiftExtractionOptions options = {}) {
  Features f;
  FeatureExtractor::Create(options)->Extract(grey, &f.keypoints,
                                             &f.descriptors);
  return f;
}

TEST(Sift, BlankAndTinyImagesGiveNoFeatures) {
  EXPECT_TRUE(
      Extract(cv::Mat(200, 300, CV_8UC1, cv::Scalar(128))).keypoints.empty());
  const Features tiny = Extract(cv::Mat(10, 12, CV_8UC1, cv::Scalar(0)));
  EXPECT_TRUE(tiny.keypoints.empty());
  EXPECT_EQ(tiny.descriptors.rows(), 0);
}

TEST(Sift, BlobsAreFoundWhereTheyAreAtTheirScale) {
  // Dark Gaussian blobs of sigma 4 px on a bright background.
  cv::Mat image(240, 320, CV_8UC1, cv::Scalar(200));
  const std::vector<cv::Point2f> centres = {
      {60.5f, 60.5f}, {200.5f, 80.5f}, {120.5f, 180.5f}};
  for (const auto& c : centres) {
    for (int y = 0; y < image.rows; ++y) {
      for (int x = 0; x < image.cols; ++x) {
        const double d2 =
            std::pow(x + 0.5 - c.x, 2) + std::pow(y + 0.5 - c.y, 2);
        image.at<uint8_t>(y, x) = static_cast<uint8_t>(std::max(
            0.0, image.at<uint8_t>(y, x) - 150 * std::exp(-d2 / (2 * 16.0))));
      }
    }
  }
  const Features f = Extract(image);
  for (const auto& c : centres) {
    bool found = false;
    for (const auto& k : f.keypoints) {
      // COLMAP convention: pixel (x, y) covers [x, x+1); DoG scale ~ sigma.
      if (std::hypot(k.x - c.x, k.y - c.y) < 0.5 && k.Scale() > 2.5 &&
          k.Scale() < 6.5) {
        found = true;
      }
    }
    EXPECT_TRUE(found) << c;
  }
  // RootSIFT bytes: every descriptor's squared entries sum to ~512^2.
  for (Eigen::Index r = 0; r < f.descriptors.rows(); ++r) {
    const double sum = f.descriptors.row(r).cast<double>().squaredNorm();
    EXPECT_NEAR(std::sqrt(sum), 512.0, 40.0);
  }
}

TEST(Sift, MaxNumFeaturesKeepsTheCoarsestLevels) {
  const cv::Mat grey = ReadGreyImage(kImage);
  ASSERT_FALSE(grey.empty());
  SiftExtractionOptions options;
  const Features all = Extract(grey, options);
  options.max_num_features = 500;
  const Features some = Extract(grey, options);
  EXPECT_LT(some.keypoints.size(), all.keypoints.size());
  EXPECT_GE(some.keypoints.size(), 500u);  // whole levels: the limit is passed
  float min_all = 1e9, min_some = 1e9;
  for (const auto& k : all.keypoints) min_all = std::min(min_all, k.Scale());
  for (const auto& k : some.keypoints) min_some = std::min(min_some, k.Scale());
  EXPECT_GT(min_some, min_all);
}

TEST(Sift, DownsampledDetectionIsScaledBack) {
  const cv::Mat grey = ReadGreyImage(kImage);
  SiftExtractionOptions options;
  options.max_image_size = 320;  // half of 640
  const Features half = Extract(grey, options);
  ASSERT_GT(half.keypoints.size(), 100u);
  float max_x = 0;
  for (const auto& k : half.keypoints) max_x = std::max(max_x, k.x);
  EXPECT_GT(max_x, 500.0f);  // original pixels, not the 320-wide copy
}

// An image larger than twice the detection size is decoded reduced and
// detected at the size of the whole decode, its keypoints in the file's
// pixels: most where the whole decode puts them (the decoder's low-pass is
// sharper than the area resize, and finds more of the finest keypoints).
TEST(Sift, ReducedDecodeDetectsAtTheSameSizeInTheFilesPixels) {
  SiftExtractionOptions options;
  options.max_image_size = 300;
  const auto extractor = FeatureExtractor::Create(options);
  EXPECT_EQ(extractor->DecodeReduction({640, 360}), 2);
  EXPECT_EQ(extractor->DecodeReduction({599, 360}), 1);
  EXPECT_EQ(extractor->DecodeReduction({1200, 300}), 4);
  EXPECT_EQ(extractor->DecodeReduction({100000, 300}), 8);
  ImageFileInfo stored;
  const cv::Mat half = ReadGreyImage(kImage, {}, 2, &stored);
  ASSERT_EQ(half.cols, 320);
  Features reduced;
  extractor->Extract(half, {stored.width, stored.height}, &reduced.keypoints,
                     &reduced.descriptors);
  const Features whole = Extract(ReadGreyImage(kImage), options);
  ASSERT_GT(whole.keypoints.size(), 200u);
  EXPECT_NEAR(static_cast<double>(reduced.keypoints.size()),
              static_cast<double>(whole.keypoints.size()),
              0.25 * whole.keypoints.size());
  size_t near = 0;
  for (const FeatureKeypoint& k : reduced.keypoints) {
    for (const FeatureKeypoint& w : whole.keypoints) {
      if (std::hypot(k.x - w.x, k.y - w.y) < 1.0) {
        ++near;
        break;
      }
    }
  }
  EXPECT_GT(near, 0.6 * reduced.keypoints.size());
  // A decode smaller than the detection size is refused.
  const cv::Mat quarter = ReadGreyImage(kImage, {}, 4, &stored);
  EXPECT_THROW(extractor->Extract(quarter, {stored.width, stored.height},
                                  &reduced.keypoints, &reduced.descriptors),
               std::invalid_argument);
}

// The order of the tiled octaves is guessed from the thread's last image of
// the same size (finest first when its finest octave was needed); right and
// wrong guesses give the features of coarsest-first detection exactly.
TEST(Sift, EitherOctaveOrderGivesTheSameFeatures) {
  const cv::Mat grey = ReadGreyImage(kImage);
  SiftExtractionOptions all;
  all.tile_size = 256;
  SiftExtractionOptions few = all;
  few.max_num_features = 300;
  Extract(grey(cv::Rect(0, 0, 400, 300)).clone(), all);  // another size
  const Features few_coarsest_first = Extract(grey, few);
  const Features all_coarsest_first = Extract(grey, all);  // few: not needed
  const Features all_finest_first = Extract(grey, all);    // guessed right
  const Features few_finest_first = Extract(grey, few);    // guessed wrong
  ASSERT_LT(few_coarsest_first.keypoints.size(),
            all_coarsest_first.keypoints.size() / 2);
  for (const auto& [a, b] :
       {std::make_pair(&all_coarsest_first, &all_finest_first),
        std::make_pair(&few_coarsest_first, &few_finest_first)}) {
    ASSERT_EQ(a->keypoints.size(), b->keypoints.size());
    for (size_t i = 0; i < a->keypoints.size(); ++i) {
      ASSERT_EQ(a->keypoints[i].x, b->keypoints[i].x) << i;
      ASSERT_EQ(a->keypoints[i].y, b->keypoints[i].y) << i;
      ASSERT_EQ(a->keypoints[i].a11, b->keypoints[i].a11) << i;
      ASSERT_EQ(a->keypoints[i].a21, b->keypoints[i].a21) << i;
    }
    EXPECT_TRUE(a->descriptors == b->descriptors);
  }
}

void ExpectSameFeatures(const Features& a, const Features& b) {
  ASSERT_EQ(a.keypoints.size(), b.keypoints.size());
  for (size_t i = 0; i < a.keypoints.size(); ++i) {
    ASSERT_EQ(a.keypoints[i].x, b.keypoints[i].x) << i;
    ASSERT_EQ(a.keypoints[i].y, b.keypoints[i].y) << i;
    ASSERT_EQ(a.keypoints[i].a11, b.keypoints[i].a11) << i;
    ASSERT_EQ(a.keypoints[i].a21, b.keypoints[i].a21) << i;
  }
  EXPECT_TRUE(a.descriptors == b.descriptors);
}

// Only the levels the feature budget keeps are described, from the level
// the thread's last image of the same size kept on: budgets that cut in
// other octaves and at other levels of the same octave make every kind of
// wrong guess (too fine, too coarse, another octave), and each gives the
// features of a first image of its size exactly. The budgets follow one
// another in every ordered pair (a de Bruijn sequence).
TEST(Sift, DescribedLevelsFollowTheBudgetWhateverTheGuess) {
  const cv::Mat grey = ReadGreyImage(kImage)(cv::Rect(0, 0, 320, 180)).clone();
  const cv::Mat other = grey(cv::Rect(0, 0, 200, 150)).clone();
  const std::vector<int> budgets = {5, 40, 400, 8192};
  const std::vector<int> order = {0, 0, 1, 0, 2, 0, 3, 1, 1,
                                  2, 1, 3, 2, 2, 3, 3, 0};
  // Tiles of 128: the budget of 5 cuts in the octave of one tile, the
  // others in octaves of several.
  SiftExtractionOptions options;
  options.tile_size = 128;
  std::vector<Features> first;  // each budget's features with no guess
  for (const int budget : budgets) {
    options.max_num_features = budget;
    Extract(other, options);
    first.push_back(Extract(grey, options));
  }
  for (size_t i = 1; i < first.size(); ++i) {
    ASSERT_GT(first[i].keypoints.size(), first[i - 1].keypoints.size());
  }
  for (size_t i = 0; i < order.size(); ++i) {
    SCOPED_TRACE(i);
    options.max_num_features = budgets[order[i]];
    ExpectSameFeatures(first[order[i]], Extract(grey, options));
  }
}

TEST(Sift, TileMarginCoversVlfeatsReach) {
  // S = 3: blur radii 5 (base) + 5 + 7 + 8 + 10 + 13 = 48 to the top level;
  // the descriptor at sigma 2.016 * 2^(3.5/3) = 4.53 reaches 48 px beyond
  // the 25 px support of level 2, plus gradient, refinement and rounding.
  SiftExtractionOptions options;
  EXPECT_EQ(SiftTileMargin(options), 82);
}

// Tiles give the features of the whole octave: the same keypoints, in the
// same order, with the same descriptors, odd sizes and both usual first
// octaves included.
TEST(Sift, TiledOctavesEqualWholeOctaves) {
  const cv::Mat full = ReadGreyImage(kImage);
  for (const cv::Rect crop :
       {cv::Rect(0, 0, 640, 360), cv::Rect(3, 1, 637, 357)}) {
    for (const int first_octave : {-1, 0}) {
      const cv::Mat grey = full(crop).clone();
      SiftExtractionOptions whole;
      whole.first_octave = first_octave;
      whole.tile_size = 0;
      SiftExtractionOptions tiled = whole;
      tiled.tile_size = 128;  // 5 x 3 tiles of the 640 x 360 octave
      const Features a = Extract(grey, whole), b = Extract(grey, tiled);
      ASSERT_GT(a.keypoints.size(), 500u);
      ASSERT_EQ(a.keypoints.size(), b.keypoints.size())
          << crop << " first octave " << first_octave;
      int descriptor_max_error = 0;
      for (size_t i = 0; i < a.keypoints.size(); ++i) {
        ASSERT_NEAR(a.keypoints[i].x, b.keypoints[i].x, 1e-3) << i;
        ASSERT_NEAR(a.keypoints[i].y, b.keypoints[i].y, 1e-3) << i;
        ASSERT_NEAR(a.keypoints[i].Scale(), b.keypoints[i].Scale(), 1e-3);
        ASSERT_NEAR(a.keypoints[i].Orientation(), b.keypoints[i].Orientation(),
                    1e-3);
        descriptor_max_error =
            std::max(descriptor_max_error, (a.descriptors.row(i).cast<int>() -
                                            b.descriptors.row(i).cast<int>())
                                               .cwiseAbs()
                                               .maxCoeff());
      }
      EXPECT_LE(descriptor_max_error, 1);
    }
  }
}

// The vectorised stages against VLFeat's own loops through the whole
// extractor: whole and tiled octaves, first octaves -1 and 0, and option
// sets alternating on one thread (its VLFeat filter is reused across
// images and must take each image's thresholds).
TEST(Sift, VectorizedStagesGiveVlfeatsFeaturesExactly) {
  const cv::Mat grey = ReadGreyImage(kImage);
  for (const int tile_size : {0, 256, 1024}) {
    for (const int first_octave : {-1, 0}) {
      for (const double peak : {0.02 / 3, 0.02}) {
        SiftExtractionOptions vlfeat;
        vlfeat.tile_size = tile_size;
        vlfeat.first_octave = first_octave;
        vlfeat.peak_threshold = peak;
        vlfeat.vectorized = false;
        SiftExtractionOptions vectorized = vlfeat;
        vectorized.vectorized = true;
        const Features a = Extract(grey, vlfeat);
        const Features b = Extract(grey, vectorized);
        ASSERT_GT(a.keypoints.size(), 100u);
        ASSERT_EQ(a.keypoints.size(), b.keypoints.size())
            << "tile " << tile_size << " octave " << first_octave;
        for (size_t i = 0; i < a.keypoints.size(); ++i) {
          const FeatureKeypoint &p = a.keypoints[i], &q = b.keypoints[i];
          ASSERT_TRUE(p.x == q.x && p.y == q.y && p.a11 == q.a11 &&
                      p.a12 == q.a12 && p.a21 == q.a21 && p.a22 == q.a22)
              << "keypoint " << i << " tile " << tile_size;
        }
        EXPECT_TRUE(a.descriptors == b.descriptors);
      }
    }
  }
}

// Matches of the image against a copy warped by a known homography: most
// ratio-test + cross-check matches must agree with it within 3 px.
TEST(Sift, MatchesUnderAKnownHomography) {
  const cv::Mat grey = ReadGreyImage(kImage);
  cv::Mat h =
      (cv::Mat_<double>(3, 3) << 0.9, 0.15, 30, -0.1, 0.95, 20, 1e-4, 5e-5, 1);
  cv::Mat warped;
  cv::warpPerspective(grey, warped, h, grey.size(), cv::INTER_LINEAR);
  const Features a = Extract(grey), b = Extract(warped);
  cv::Mat da, db;
  cv::Mat(a.descriptors.rows(), 128, CV_8UC1, (void*)a.descriptors.data())
      .convertTo(da, CV_32F);
  cv::Mat(b.descriptors.rows(), 128, CV_8UC1, (void*)b.descriptors.data())
      .convertTo(db, CV_32F);
  cv::BFMatcher matcher(cv::NORM_L2, /*crossCheck=*/false);
  std::vector<std::vector<cv::DMatch>> ab, ba;
  matcher.knnMatch(da, db, ab, 2);
  matcher.knnMatch(db, da, ba, 1);
  int kept = 0, correct = 0;
  for (const auto& m : ab) {
    if (m.size() < 2 || m[0].distance > 0.8f * m[1].distance) continue;
    if (ba[m[0].trainIdx][0].trainIdx != m[0].queryIdx) continue;
    ++kept;
    // COLMAP pixel centres are at +0.5; OpenCV's warp maps pixel centres at
    // integers.
    const FeatureKeypoint& p = a.keypoints[m[0].queryIdx];
    const FeatureKeypoint& q = b.keypoints[m[0].trainIdx];
    const cv::Mat x = h * (cv::Mat_<double>(3, 1) << p.x - 0.5, p.y - 0.5, 1);
    const double u = x.at<double>(0) / x.at<double>(2) + 0.5;
    const double v = x.at<double>(1) / x.at<double>(2) + 0.5;
    correct += std::hypot(u - q.x, v - q.y) < 3.0;
  }
  std::printf("homography: %zu / %zu features, %d matches, %d correct\n",
              a.keypoints.size(), b.keypoints.size(), kept, correct);
  EXPECT_GT(kept, 300);
  EXPECT_GT(correct, 0.9 * kept);
}

// The reference: COLMAP 3.8's CPU SIFT on the same image. Same algorithm and
// parameters, so the same features up to JPEG decoding differences; with
// the upsampled first octave (COLMAP's default) and without (SiftGPU's).
class SiftAgainstColmap : public testing::TestWithParam<int> {};

TEST_P(SiftAgainstColmap, AgreesWithColmap) {
  if (std::system("command -v colmap > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "colmap is not installed";
  }
  const int first_octave = GetParam();
  const auto dir = std::filesystem::temp_directory_path() /
                   ("obsfm_sift_colmap" + std::to_string(first_octave));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "images");
  std::filesystem::copy(kImage, dir / "images" / "a.jpg");
  const std::string db_path = (dir / "colmap.db").string();
  ASSERT_EQ(std::system(
                ("QT_QPA_PLATFORM=offscreen colmap feature_extractor "
                 "--database_path " +
                 db_path + " --image_path " + (dir / "images").string() +
                 " --SiftExtraction.use_gpu 0 --SiftExtraction.first_octave " +
                 std::to_string(first_octave) + " > /dev/null 2>&1")
                    .c_str()),
            0);
  const Database db = Database::Open(db_path);
  const FeatureKeypoints ck = db.ReadKeypoints(1);
  const FeatureDescriptors cd = db.ReadDescriptors(1);
  SiftExtractionOptions options;
  options.first_octave = first_octave;
  const Features ours = Extract(ReadGreyImage(kImage), options);
  EXPECT_NEAR(static_cast<double>(ours.keypoints.size()) / ck.size(), 1.0,
              0.02);
  // For each of our keypoints the nearest COLMAP keypoint: most are within
  // 0.1 px and their descriptors nearly equal (same byte layout).
  int close = 0;
  double descriptor_error = 0;
  for (size_t i = 0; i < ours.keypoints.size(); ++i) {
    const auto& k = ours.keypoints[i];
    double best = 1e9;
    size_t best_j = 0;
    for (size_t j = 0; j < ck.size(); ++j) {
      const double d = std::hypot(ck[j].x - k.x, ck[j].y - k.y) +
                       std::abs(ck[j].Orientation() - k.Orientation());
      if (d < best) best = d, best_j = j;
    }
    if (best < 0.1) {
      ++close;
      descriptor_error +=
          (ours.descriptors.row(i).cast<int>() - cd.row(best_j).cast<int>())
              .cwiseAbs()
              .sum();
    }
  }
  std::printf(
      "colmap %zu keypoints, ours %zu; %d within 0.1 px, mean L1 "
      "descriptor difference %.1f (of 128 bytes)\n",
      ck.size(), ours.keypoints.size(), close, descriptor_error / close);
  EXPECT_GT(close, 0.6 * ours.keypoints.size());
  EXPECT_LT(descriptor_error / close, 200.0);
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(FirstOctave, SiftAgainstColmap,
                         testing::Values(-1, 0));

TEST(Sift, FirstOctaveOutsideItsRangeIsRefused) {
  SiftExtractionOptions options;
  for (const int first_octave : {-2, 4}) {
    options.first_octave = first_octave;
    EXPECT_THROW(options.Check(), std::invalid_argument) << first_octave;
  }
  options.first_octave = 0;
  EXPECT_NO_THROW(options.Check());
}

}  // namespace
}  // namespace obsfm
