// Correct matches of our SIFT under known homographies, side by side with
// COLMAP 3.8's CPU SIFT on the same images (tools/bench/sift_vs_colmap.sh):
//   obsfm_bench_sift_homography --make DIR IMAGE...   writes DIR/images: each
//       image (longest side 1600 px) and 3 warps of it, and
//       DIR/homographies.txt
//   obsfm_bench_sift_homography --evaluate DIR COLMAP_DB
// Both feature sets are matched with the same matcher (ratio 0.8, cross
// check); a match is correct within 3 px of the known homography.
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "obsfm/feature/sift.h"
#include "obsfm/io/database.h"
#include "obsfm/matching/matcher.h"

namespace fs = std::filesystem;
using namespace obsfm;

namespace {

struct Pair {
  std::string reference, warped;
  cv::Mat h;  // reference pixel (centre convention) -> warped pixel
};

std::vector<Pair> ReadPairs(const fs::path& dir) {
  std::vector<Pair> pairs;
  std::ifstream in(dir / "homographies.txt");
  Pair p;
  while (in >> p.reference >> p.warped) {
    p.h = cv::Mat(3, 3, CV_64F);
    for (int i = 0; i < 9; ++i) in >> p.h.at<double>(i / 3, i % 3);
    pairs.push_back(p);
    p = Pair();
  }
  return pairs;
}

int CorrectMatches(const FeatureKeypoints& k1, const FeatureDescriptors& d1,
                   const FeatureKeypoints& k2, const FeatureDescriptors& d2,
                   const cv::Mat& h, int* total) {
  const FeatureMatches matches = FeatureMatcher::Create({})->Match(d1, d2);
  int correct = 0;
  for (const FeatureMatch& m : matches) {
    const FeatureKeypoint& p = k1[m.idx1];
    const FeatureKeypoint& q = k2[m.idx2];
    const cv::Mat x = h * (cv::Mat_<double>(3, 1) << p.x - 0.5, p.y - 0.5, 1);
    const double u = x.at<double>(0) / x.at<double>(2) + 0.5;
    const double v = x.at<double>(1) / x.at<double>(2) + 0.5;
    correct += std::hypot(u - q.x, v - q.y) < 3.0;
  }
  *total = static_cast<int>(matches.size());
  return correct;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 4 && std::string(argv[1]) == "--make") {
    const fs::path dir = argv[2];
    fs::create_directories(dir / "images");
    std::ofstream out(dir / "homographies.txt");
    const double warps[3][9] = {
        {0.9, 0.1, 60, -0.08, 0.95, 40, 5e-5, 2e-5, 1},      // mild
        {0.7, 0.25, 150, -0.2, 0.8, 120, 1.5e-4, 8e-5, 1},   // strong
        {0.55, -0.1, 300, 0.15, 0.6, 150, -1e-4, 2e-4, 1}};  // scale + tilt
    for (int a = 3; a < argc; ++a) {
      cv::Mat image = cv::imread(argv[a], cv::IMREAD_COLOR);
      if (image.empty()) {
        fmt::print(stderr, "error: {}: not a readable image\n", argv[a]);
        return 2;
      }
      const double scale = 1600.0 / std::max(image.cols, image.rows);
      cv::resize(image, image, cv::Size(), scale, scale, cv::INTER_AREA);
      const std::string stem = fs::path(argv[a]).stem().string();
      const std::string reference = stem + ".png";
      cv::imwrite((dir / "images" / reference).string(), image);
      for (int w = 0; w < 3; ++w) {
        const cv::Mat h(3, 3, CV_64F, const_cast<double*>(warps[w]));
        cv::Mat warped;
        cv::warpPerspective(image, warped, h, image.size());
        const std::string name = fmt::format("{}_h{}.png", stem, w);
        cv::imwrite((dir / "images" / name).string(), warped);
        out << reference << " " << name;
        for (int i = 0; i < 9; ++i)
          out << " " << fmt::format("{:.10g}", warps[w][i]);
        out << "\n";
      }
    }
    return 0;
  }
  if (argc == 4 && std::string(argv[1]) == "--evaluate") {
    const fs::path dir = argv[2];
    const Database colmap = Database::Open(argv[3]);
    const auto extractor = FeatureExtractor::Create({});
    std::map<std::string, std::pair<FeatureKeypoints, FeatureDescriptors>> ours;
    auto features = [&](const std::string& name) -> const auto& {
      auto it = ours.find(name);
      if (it == ours.end()) {
        FeatureKeypoints k;
        FeatureDescriptors d;
        extractor->Extract(ReadGreyImage((dir / "images" / name).string()), &k,
                           &d);
        it = ours.emplace(name, std::make_pair(std::move(k), std::move(d)))
                 .first;
      }
      return it->second;
    };
    int sum_ours = 0, sum_colmap = 0;
    for (const Pair& p : ReadPairs(dir)) {
      const auto& a = features(p.reference);
      const auto& b = features(p.warped);
      int total_ours = 0, total_colmap = 0;
      const int correct_ours = CorrectMatches(a.first, a.second, b.first,
                                              b.second, p.h, &total_ours);
      const int64_t ia = colmap.ReadImage(p.reference)->image_id;
      const int64_t ib = colmap.ReadImage(p.warped)->image_id;
      const int correct_colmap =
          CorrectMatches(colmap.ReadKeypoints(ia), colmap.ReadDescriptors(ia),
                         colmap.ReadKeypoints(ib), colmap.ReadDescriptors(ib),
                         p.h, &total_colmap);
      fmt::print(
          "{} -> {}: ours {} correct of {} ({} / {} features), COLMAP {} of {} "
          "({} / {}), ratio {:.3f}\n",
          p.reference, p.warped, correct_ours, total_ours, a.first.size(),
          b.first.size(), correct_colmap, total_colmap,
          colmap.ReadKeypoints(ia).size(), colmap.ReadKeypoints(ib).size(),
          correct_colmap ? double(correct_ours) / correct_colmap : 0.0);
      sum_ours += correct_ours;
      sum_colmap += correct_colmap;
    }
    fmt::print("total correct matches: ours {}, COLMAP {}, ratio {:.3f}\n",
               sum_ours, sum_colmap,
               sum_colmap ? double(sum_ours) / sum_colmap : 0.0);
    return 0;
  }
  fmt::print(stderr,
             "usage: {0} --make DIR IMAGE... | {0} --evaluate DIR COLMAP_DB\n",
             argv[0]);
  return 2;
}
