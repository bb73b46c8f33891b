// Feature extraction and matching throughput on the CPU backend:
//   obsfm_bench_features IMAGE   (e.g.
//   ../shared/data/brighton_beach/images/DJI_0018.JPG)
// Extraction at 1000x750, 2000x1500 and 4000x2250 (the image resized), and
// matching of 4k to 32k features against a second view (the image warped).
#include <fmt/format.h>

#include <opencv2/imgproc.hpp>

#include "obsfm/feature/sift.h"
#include "obsfm/matching/matcher.h"
#include "obsfm/util/timer.h"

int main(int argc, char** argv) {
  using namespace obsfm;
  if (argc < 2) {
    fmt::print(stderr, "usage: {} IMAGE\n", argv[0]);
    return 2;
  }
  const cv::Mat grey = ReadGreyImage(argv[1]);
  if (grey.empty()) {
    fmt::print(stderr, "error: {}: not a readable image\n", argv[1]);
    return 2;
  }
  SiftExtractionOptions options;
  const auto extractor = FeatureExtractor::Create(options);
  for (const cv::Size size :
       {cv::Size(1000, 750), cv::Size(2000, 1500), cv::Size(4000, 2250)}) {
    cv::Mat image;
    cv::resize(grey, image, size, 0, 0, cv::INTER_AREA);
    FeatureKeypoints keypoints;
    FeatureDescriptors descriptors;
    Timer timer;
    extractor->Extract(image, &keypoints, &descriptors);
    const double s = timer.ElapsedSeconds();
    fmt::print(
        "extract {}x{}: {} features, {:.2f} s, {:.3f} images/s (1 thread)\n",
        size.width, size.height, keypoints.size(), s, 1.0 / s);
  }
  cv::Mat image, warped;
  cv::resize(grey, image, cv::Size(4000, 2250), 0, 0, cv::INTER_AREA);
  const cv::Mat h = (cv::Mat_<double>(3, 3) << 0.95, 0.1, 100, -0.08, 0.97, 60,
                     1e-5, 5e-6, 1);
  cv::warpPerspective(image, warped, h, image.size());
  FeatureKeypoints k1, k2;
  FeatureDescriptors d1, d2;
  // Up to 32k features, so the matcher is also timed beyond the default.
  SiftExtractionOptions many = options;
  many.max_num_features = 32768;
  const auto many_extractor = FeatureExtractor::Create(many);
  many_extractor->Extract(image, &k1, &d1);
  many_extractor->Extract(warped, &k2, &d2);
  // Brute force against FLANN on the same sets: matches, how many agree
  // with the known homography (< 3 px), time.
  MatchingOptions brute, flann;
  flann.flann_min_features = 1;
  for (const int n : {4096, 8192, 16384, 32768}) {
    const int a = std::min<int>(n, d1.rows()), b = std::min<int>(n, d2.rows());
    const FeatureDescriptors s1 = d1.topRows(a), s2 = d2.topRows(b);
    for (const auto& [name, options] :
         {std::pair{"brute force", brute}, std::pair{"flann", flann}}) {
      const auto matcher = FeatureMatcher::Create(options);
      Timer timer;
      const int repeats = 3;
      FeatureMatches matches;
      for (int r = 0; r < repeats; ++r) matches = matcher->Match(s1, s2);
      const double s = timer.ElapsedSeconds() / repeats;
      int correct = 0;
      for (const FeatureMatch& m : matches) {
        const FeatureKeypoint& p = k1[m.idx1];
        const FeatureKeypoint& q = k2[m.idx2];
        const cv::Mat x =
            h * (cv::Mat_<double>(3, 1) << p.x - 0.5, p.y - 0.5, 1);
        const double u = x.at<double>(0) / x.at<double>(2) + 0.5;
        const double v = x.at<double>(1) / x.at<double>(2) + 0.5;
        correct += std::hypot(u - q.x, v - q.y) < 3.0;
      }
      fmt::print(
          "match {} x {} features, {}: {} matches ({} correct), {:.3f} s, "
          "{:.2f} pairs/s (1 thread)\n",
          a, b, name, matches.size(), correct, s, 1.0 / s);
    }
  }
  return 0;
}
