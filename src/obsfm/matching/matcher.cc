#include "obsfm/matching/matcher.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <memory>
#include <opencv2/core/eigen.hpp>
#include <opencv2/flann.hpp>
#include <stdexcept>
#include <vector>

#include "match_numerics.h"
#include "obsfm/matching/descriptor_products.h"
#include "obsfm/matching/two_nearest.h"

namespace obsfm {
namespace {

// Approximate nearest neighbours of each row of `queries` among `data`
// (FLANN randomised kd-trees, COLMAP 3.8's CPU matcher: 4 trees, 128
// leaves checked), with exact dot products for the two candidates.
std::vector<TwoNearest> FlannBests(const FeatureDescriptors& queries,
                                   const FeatureDescriptors& data,
                                   const MatchingOptions& options) {
  std::vector<TwoNearest> bests(queries.rows());
  cv::Mat q, d;
  cv::eigen2cv(Eigen::MatrixXf(queries.cast<float>()), q);
  cv::eigen2cv(Eigen::MatrixXf(data.cast<float>()), d);
  // FLANN draws its randomised trees from OpenCV's generator of this
  // thread, whose state depends on what the thread ran before: seeded by
  // the pair's sizes, the trees (and so the matches) do not depend on which
  // thread, or which rank of a cluster, matched the pair.
  cvflann::seed_random(
      static_cast<unsigned>(queries.rows() * 2654435761u + data.rows()));
  cv::flann::Index index(d, cv::flann::KDTreeIndexParams(options.flann_trees),
                         cvflann::FLANN_DIST_L2);
  const int k = std::min<int>(2, data.rows());
  cv::Mat indices, distances;
  index.knnSearch(q, indices, distances, k,
                  cv::flann::SearchParams(options.flann_checks));
  for (Eigen::Index r = 0; r < queries.rows(); ++r) {
    for (int c = 0; c < k; ++c) {
      const int j = indices.at<int>(r, c);
      if (j < 0 || j >= data.rows()) continue;
      const float dot =
          queries.row(r).cast<float>().dot(data.row(j).cast<float>());
      bests[r].Add(dot, j);
    }
  }
  return bests;
}

// The epipolar band of a guide as every backend evaluates it (float,
// match_numerics.h): the lines of the first image's points, then a test of
// each candidate.
class BandMask {
 public:
  explicit BandMask(const EpipolarGuide& guide)
      : guide_(guide), band_(guide.AsFloat()) {}
  // Sets the products of rows start.. (row-major, `stride` floats a row,
  // `columns` candidates) off the band to -1.
  void Mask(std::ptrdiff_t start, std::ptrdiff_t count, std::ptrdiff_t columns,
            std::ptrdiff_t stride, float* dots) const {
    for (std::ptrdiff_t r = 0; r < count; ++r) {
      const Eigen::Vector2f x = guide_.points1.at(start + r).cast<float>();
      float line[3];
      for (int k = 0; k < 3; ++k) {
        line[k] = obsfm_epipolar_line(band_.e[3 * k], band_.e[3 * k + 1],
                                      band_.e[3 * k + 2], x.x(), x.y());
      }
      for (std::ptrdiff_t j = 0; j < columns; ++j) {
        const Eigen::Vector2f y = guide_.points2.at(j).cast<float>();
        if (obsfm_outside_band(line[0], line[1], line[2], y.x(), y.y(),
                               band_.max_distance_sq)) {
          dots[r * stride + j] = -1;
        }
      }
    }
  }

 private:
  const EpipolarGuide& guide_;
  const EpipolarGuide::FloatBand band_;
};

// On the CPU: brute force over every exact dot product (descriptors are
// unit vectors scaled to 512), in row blocks that stay in cache, then
// COLMAP's rule: the best neighbour within max_distance whose angular
// distance is below max_ratio times the second best, kept when the reverse
// search agrees.
class BruteForceMatcher : public FeatureMatcher {
 public:
  explicit BruteForceMatcher(const MatchingOptions& options)
      : FeatureMatcher(options) {}
  ComputeBackend backend() const override { return ComputeBackend::kCpu; }

  FeatureMatches Match(const FeatureDescriptors& d1,
                       const FeatureDescriptors& d2,
                       const EpipolarGuide* guide) const override {
    if (d1.rows() == 0 || d2.rows() == 0) return {};
    // Large sets without a guide, when asked for: approximate neighbours.
    if (!guide && options_.flann_min_features > 0 &&
        std::min(d1.rows(), d2.rows()) >= options_.flann_min_features) {
      return MatchesFromNeighbours(options_, FlannBests(d1, d2, options_),
                                   FlannBests(d2, d1, options_));
    }
    const DescriptorProducts products(d2, options_.dot_kernel);
    TwoNearestScan scan(static_cast<int>(d1.rows()),
                        static_cast<int>(d2.rows()));
    const auto band = guide ? std::make_unique<BandMask>(*guide) : nullptr;
    // About 256k products (1 MB) a block: in the core's L2 cache.
    constexpr int kRows = DescriptorProducts::kRowGranularity;
    const std::ptrdiff_t kBlock = std::max<std::ptrdiff_t>(
        kRows, (1 << 18) / products.stride() / kRows * kRows);
    std::vector<float> dots;
    for (std::ptrdiff_t start = 0; start < d1.rows(); start += kBlock) {
      const std::ptrdiff_t count = std::min(kBlock, d1.rows() - start);
      products.Compute(d1, start, count, &dots);
      if (band)
        band->Mask(start, count, d2.rows(), products.stride(), dots.data());
      scan.AddRows(dots.data(), products.stride(), static_cast<int>(start),
                   static_cast<int>(count));
    }
    return MatchesFromNeighbours(options_, scan.rows(), scan.columns());
  }
};

}  // namespace

void MatchingOptions::Check() const {
  if (!(max_ratio > 0 && max_ratio <= 1)) {
    throw std::invalid_argument("max_ratio must lie in (0, 1]");
  }
  if (!(max_distance > 0))
    throw std::invalid_argument("max_distance must be > 0");
  if (max_num_matches < 1) {
    throw std::invalid_argument("max_num_matches must be >= 1");
  }
  if (flann_min_features < 0 || flann_trees < 1 || flann_checks < 1) {
    throw std::invalid_argument(
        "flann_min_features must be >= 0, flann_trees and flann_checks >= 1");
  }
}

std::vector<FeatureMatches> FeatureMatcher::MatchBatch(
    const std::vector<Task>& tasks) const {
  std::vector<FeatureMatches> out;
  out.reserve(tasks.size());
  for (const Task& t : tasks) {
    out.push_back(Match(*t.descriptors1, *t.descriptors2, t.guide));
  }
  return out;
}

std::unique_ptr<FeatureMatcher> FeatureMatcher::Create(
    const MatchingOptions& options) {
  options.Check();
  return ComputeRegistry::Default().Create<FeatureMatcher, MatchingOptions>(
      options.compute, "matching", options, [](const MatchingOptions& o) {
        return std::make_unique<BruteForceMatcher>(o);
      });
}

}  // namespace obsfm
