#include "obsfm/matching/matcher.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>
#include <thread>
#include <tuple>

#include "obsfm/feature/sift.h"
#include "obsfm/matching/two_view.h"

namespace obsfm {
namespace {

const std::string kImage =
    std::string(OBSFM_TEST_DATA_DIR) + "/brighton_beach/images/DJI_0018.JPG";

struct Features {
  FeatureKeypoints keypoints;
  FeatureDescriptors descriptors;
};

Features Extract(const cv::Mat& grey) {
  Features f;
  FeatureExtractor::Create({})->Extract(grey, &f.keypoints, &f.descriptors);
  return f;
}

// Unit descriptors scaled to 512 as uint8, with chosen angles between them.
FeatureDescriptors Descriptors(const std::vector<Eigen::VectorXf>& rows) {
  FeatureDescriptors d(rows.size(), 128);
  for (size_t r = 0; r < rows.size(); ++r) {
    const Eigen::VectorXf u = rows[r].normalized() * 512.0f;
    for (int c = 0; c < 128; ++c) {
      d(r, c) =
          static_cast<uint8_t>(std::clamp(std::round(u[c]), 0.0f, 255.0f));
    }
  }
  return d;
}

TEST(Matcher, RatioDistanceAndCrossCheck) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> value(0, 1);
  auto random = [&] {
    Eigen::VectorXf v(128);
    for (int i = 0; i < 128; ++i) v[i] = value(rng) < 0.25f ? value(rng) : 0.0f;
    return v;
  };
  const Eigen::VectorXf a = random(), b = random(), c = random();
  Eigen::VectorXf a_near = a, b_near = b;
  for (int i = 0; i < 128; i += 16) a_near[i] += 0.02f, b_near[i] += 0.02f;
  // Query a: one near copy among random others -> matched.
  // Query b: two near copies -> ambiguous, fails the ratio test.
  const FeatureDescriptors d1 = Descriptors({a, b, c});
  const FeatureDescriptors d2 =
      Descriptors({random(), a_near, b_near, b_near, random()});
  const auto matcher = FeatureMatcher::Create({});
  const FeatureMatches m = matcher->Match(d1, d2);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0], (FeatureMatch{0, 1}));
  // Nothing to match against: no matches, no crash.
  EXPECT_TRUE(matcher->Match(d1, FeatureDescriptors(0, 128)).empty());
  MatchingOptions options;
  options.compute.backend = ComputeBackend::kOpenCl;
  EXPECT_THROW(FeatureMatcher::Create(options), std::runtime_error);
}

TEST(Matcher, EpipolarGuideRemovesOffLineDistractors) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> value(0, 1);
  Eigen::VectorXf a(128);
  for (int i = 0; i < 128; ++i) a[i] = value(rng);
  // Image 2 holds the true match of point (0, 0) and an equal distractor:
  // unguided, the ratio test rejects the ambiguous pair.
  const FeatureDescriptors d1 = Descriptors({a});
  const FeatureDescriptors d2 = Descriptors({a, a});
  const auto matcher = FeatureMatcher::Create({});
  EXPECT_TRUE(matcher->Match(d1, d2).empty());
  // Pure sideways motion: epipolar lines are horizontal (y' = y). The true
  // match lies on the line of point 1, the distractor 0.3 above it.
  EpipolarGuide guide;
  guide.E << 0, 0, 0, 0, 0, -1, 0, 1, 0;  // [t]x with t = (1, 0, 0), R = I
  guide.points1 = {Eigen::Vector2d(0.1, 0.2)};
  guide.points2 = {Eigen::Vector2d(-0.2, 0.2), Eigen::Vector2d(0.0, 0.5)};
  guide.max_distance = 0.05;
  const FeatureMatches guided = matcher->Match(d1, d2, &guide);
  ASSERT_EQ(guided.size(), 1u);
  EXPECT_EQ(guided[0], (FeatureMatch{0, 0}));
}

// A homography that keeps most of the Brighton image in view.
cv::Mat KnownHomography() {
  return (cv::Mat_<double>(3, 3) << 0.95, 0.1, 25, -0.08, 0.97, 15, 5e-5, 2e-5,
          1);
}

// Features of the test image and of its warp by h.
std::pair<Features, Features> ImageAndWarp(const cv::Mat& h) {
  const cv::Mat grey = ReadGreyImage(kImage);
  cv::Mat warped;
  cv::warpPerspective(grey, warped, h, grey.size());
  return {Extract(grey), Extract(warped)};
}

// FLANN's approximate neighbours give nearly the brute-force matches.
TEST(Matcher, FlannAgreesWithBruteForce) {
  const cv::Mat h = KnownHomography();
  const auto [a, b] = ImageAndWarp(h);
  MatchingOptions brute, flann;
  brute.flann_min_features = 0;
  flann.flann_min_features = 1;
  const FeatureMatches exact =
      FeatureMatcher::Create(brute)->Match(a.descriptors, b.descriptors);
  const FeatureMatches approximate =
      FeatureMatcher::Create(flann)->Match(a.descriptors, b.descriptors);
  ASSERT_GT(exact.size(), 500u);
  std::set<std::pair<uint32_t, uint32_t>> exact_set;
  for (const FeatureMatch& m : exact) exact_set.insert({m.idx1, m.idx2});
  size_t shared = 0;
  for (const FeatureMatch& m : approximate) {
    shared += exact_set.count({m.idx1, m.idx2});
  }
  EXPECT_GT(shared, 0.97 * exact.size());
  EXPECT_LT(approximate.size(), 1.03 * exact.size());
}

// FLANN's trees are random: they must not depend on what the thread drew
// before, or a pair's matches would depend on which thread (or cluster
// rank) took it.
TEST(Matcher, FlannMatchesDoNotDependOnTheThreadsHistory) {
  // Named, not structured bindings: the threads' lambdas capture them.
  const auto images = ImageAndWarp(KnownHomography());
  const Features& a = images.first;
  const Features& b = images.second;
  MatchingOptions flann;
  flann.flann_min_features = 1;
  const auto matcher = FeatureMatcher::Create(flann);
  FeatureMatches fresh, after_other_work;
  std::thread([&] {
    fresh = matcher->Match(a.descriptors, b.descriptors);
  }).join();
  std::thread([&] {
    matcher->Match(b.descriptors, a.descriptors);
    for (int i = 0; i < 1000; ++i) cv::theRNG().next();
    after_other_work = matcher->Match(a.descriptors, b.descriptors);
  }).join();
  ASSERT_GT(fresh.size(), 500u);
  ASSERT_EQ(fresh.size(), after_other_work.size());
  for (size_t i = 0; i < fresh.size(); ++i) {
    ASSERT_EQ(fresh[i].idx1, after_other_work[i].idx1) << i;
    ASSERT_EQ(fresh[i].idx2, after_other_work[i].idx2) << i;
  }
}

// A 1000 x 800 pinhole camera, f = 900 px.
CameraIntrinsics Camera1000x800() {
  CameraIntrinsics camera;
  camera.width = 1000;
  camera.height = 800;
  camera.focal_px = 900;
  camera.cx = 500;
  camera.cy = 400;
  return camera;
}

TEST(TwoView, HomographyPairIsPlanarWithCorrectInliers) {
  const cv::Mat h = KnownHomography();
  const auto [a, b] = ImageAndWarp(h);
  const FeatureMatches matches =
      FeatureMatcher::Create({})->Match(a.descriptors, b.descriptors);
  CameraIntrinsics camera;
  camera.width = 640;
  camera.height = 360;
  camera.focal_px = 365.7;
  camera.cx = 320;
  camera.cy = 180;
  const TwoViewGeometry g = EstimateTwoViewGeometry(
      camera, false, a.keypoints, camera, false, b.keypoints, matches, {});
  EXPECT_EQ(g.config, TwoViewConfig::kPlanarOrPanoramic);
  ASSERT_GT(g.inlier_matches.size(), 300u);
  // Every inlier agrees with the known homography within the RANSAC error.
  int agree = 0;
  for (const FeatureMatch& m : g.inlier_matches) {
    const FeatureKeypoint& p = a.keypoints[m.idx1];
    const FeatureKeypoint& q = b.keypoints[m.idx2];
    const cv::Mat x = h * (cv::Mat_<double>(3, 1) << p.x - 0.5, p.y - 0.5, 1);
    const double u = x.at<double>(0) / x.at<double>(2) + 0.5;
    const double v = x.at<double>(1) / x.at<double>(2) + 0.5;
    agree += std::hypot(u - q.x, v - q.y) < 4.0;
  }
  EXPECT_GT(agree, 0.98 * g.inlier_matches.size());
}

TEST(TwoView, GeneralMotionIsCalibratedWithTheTruePose) {
  // Random 3D points seen by two cameras 30 m apart with known intrinsics.
  const CameraIntrinsics camera = Camera1000x800();
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> xy(-60, 60), depth(80, 160);
  std::normal_distribution<double> noise(0, 0.5);
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.2, 1, 0.1).normalized())
          .toRotationMatrix();
  const Eigen::Vector3d t(-30, 2, 1);
  FeatureKeypoints k1, k2;
  FeatureMatches matches;
  while (k1.size() < 300) {
    const Eigen::Vector3d p(xy(rng), xy(rng), depth(rng));
    const Eigen::Vector3d q = r * p + t;
    if (q.z() <= 0) continue;
    const Eigen::Vector2d a = camera.ProjectToPixel(p),
                          b = camera.ProjectToPixel(q);
    if (a.x() < 0 || a.x() > 1000 || b.x() < 0 || b.x() > 1000) continue;
    matches.push_back(
        {static_cast<uint32_t>(k1.size()), static_cast<uint32_t>(k1.size())});
    k1.push_back(
        {float(a.x() + noise(rng)), float(a.y() + noise(rng)), 1, 0, 0, 1});
    k2.push_back(
        {float(b.x() + noise(rng)), float(b.y() + noise(rng)), 1, 0, 0, 1});
  }
  // 20 % outliers.
  std::uniform_real_distribution<double> pixel(0, 800);
  for (size_t i = 0; i < k2.size(); i += 5)
    k2[i] = {float(pixel(rng)), float(pixel(rng)), 1, 0, 0, 1};
  const TwoViewGeometry g =
      EstimateTwoViewGeometry(camera, true, k1, camera, true, k2, matches, {});
  EXPECT_EQ(g.config, TwoViewConfig::kCalibrated);
  EXPECT_NEAR(static_cast<double>(g.inlier_matches.size()), 240.0, 15.0);
  const Eigen::Quaterniond q(g.qvec[0], g.qvec[1], g.qvec[2], g.qvec[3]);
  EXPECT_LT(Eigen::AngleAxisd(q.toRotationMatrix().transpose() * r).angle(),
            0.01);
  EXPECT_GT(g.tvec.normalized().dot(t.normalized()), 0.999);
  // A focal length prior off by half: E explains far fewer matches than F,
  // so F is kept (COLMAP's rule).
  CameraIntrinsics wrong = camera;
  wrong.focal_px = 450;
  const TwoViewGeometry u =
      EstimateTwoViewGeometry(wrong, true, k1, wrong, true, k2, matches, {});
  EXPECT_EQ(u.config, TwoViewConfig::kUncalibrated);
  EXPECT_NEAR(static_cast<double>(u.inlier_matches.size()), 240.0, 15.0);
  // Too few matches: degenerate.
  const FeatureMatches few(matches.begin(), matches.begin() + 10);
  EXPECT_EQ(EstimateTwoViewGeometry(camera, true, k1, camera, true, k2, few, {})
                .config,
            TwoViewConfig::kDegenerate);
}

// A mark printed at the same place on two images (a logo, a timestamp):
// matches in the border frames moved by one translation.
TEST(TwoView, BorderMatchesOfOneTranslationAreAWatermark) {
  const CameraIntrinsics camera = Camera1000x800();
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> x(0, 1000), y(0, 800);
  std::normal_distribution<double> noise(0, 0.3);
  // Border frame: 0.1 x the diagonal (128 px) from each edge.
  auto make = [&](bool border_only) {
    FeatureKeypoints k1, k2;
    FeatureMatches matches;
    while (k1.size() < 120) {
      const double u = x(rng), v = y(rng);
      const bool border = u < 128 || u > 872 || v < 128 || v > 672;
      if (border_only && !border) continue;
      matches.push_back(
          {static_cast<uint32_t>(k1.size()), static_cast<uint32_t>(k1.size())});
      k1.push_back({float(u), float(v), 1, 0, 0, 1});
      k2.push_back(
          {float(u + 2 + noise(rng)), float(v - 1 + noise(rng)), 1, 0, 0, 1});
    }
    return std::make_tuple(k1, k2, matches);
  };
  const auto [b1, b2, border_matches] = make(true);
  EXPECT_EQ(EstimateTwoViewGeometry(camera, false, b1, camera, false, b2,
                                    border_matches, {})
                .config,
            TwoViewConfig::kWatermark);
  VerificationOptions no_test;
  no_test.detect_watermark = false;
  EXPECT_EQ(EstimateTwoViewGeometry(camera, false, b1, camera, false, b2,
                                    border_matches, no_test)
                .config,
            TwoViewConfig::kPlanarOrPanoramic);
  // A large shift of border points is strip overlap, not a mark: the mark
  // stays in place (the border matches above moved 2.2 px).
  FeatureKeypoints s2 = b2;
  for (FeatureKeypoint& k : s2) k.x += 200;
  EXPECT_NE(EstimateTwoViewGeometry(camera, false, b1, camera, false, s2,
                                    border_matches, {})
                .config,
            TwoViewConfig::kWatermark);
  // The same motion over the whole image is the scene, not a mark.
  const auto [w1, w2, whole_matches] = make(false);
  EXPECT_EQ(EstimateTwoViewGeometry(camera, false, w1, camera, false, w2,
                                    whole_matches, {})
                .config,
            TwoViewConfig::kPlanarOrPanoramic);
}

}  // namespace
}  // namespace obsfm
