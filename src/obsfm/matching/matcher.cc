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
  // Sets the dot products of rows start.. off the band to -1.
  void Mask(Eigen::Index start, Eigen::MatrixXf* dots) const {
    for (Eigen::Index r = 0; r < dots->rows(); ++r) {
      const Eigen::Vector2f x = guide_.points1.at(start + r).cast<float>();
      float line[3];
      for (int k = 0; k < 3; ++k) {
        line[k] = obsfm_epipolar_line(band_.e[3 * k], band_.e[3 * k + 1],
                                      band_.e[3 * k + 2], x.x(), x.y());
      }
      for (Eigen::Index j = 0; j < dots->cols(); ++j) {
        const Eigen::Vector2f y = guide_.points2.at(j).cast<float>();
        if (obsfm_outside_band(line[0], line[1], line[2], y.x(), y.y(),
                               band_.max_distance_sq)) {
          (*dots)(r, j) = -1;
        }
      }
    }
  }

 private:
  const EpipolarGuide& guide_;
  const EpipolarGuide::FloatBand band_;
};

// On the CPU: brute force, one float matrix product for all dot products
// (descriptors are unit vectors scaled to 512), then COLMAP's rule: the best
// neighbour within max_distance whose angular distance is below max_ratio
// times the second best, kept when the reverse search agrees.
class BruteForceMatcher : public FeatureMatcher {
 public:
  explicit BruteForceMatcher(const MatchingOptions& options)
      : FeatureMatcher(options) {}
  ComputeBackend backend() const override { return ComputeBackend::kCpu; }

  FeatureMatches Match(const FeatureDescriptors& d1,
                       const FeatureDescriptors& d2,
                       const EpipolarGuide* guide) const override {
    if (d1.rows() == 0 || d2.rows() == 0) return {};
    // Large sets without a guide: approximate neighbours.
    if (!guide && options_.flann_min_features > 0 &&
        std::min(d1.rows(), d2.rows()) >= options_.flann_min_features) {
      return MatchesFromNeighbours(options_, FlannBests(d1, d2, options_),
                                   FlannBests(d2, d1, options_));
    }
    const Eigen::MatrixXf b = d2.cast<float>();
    // Best and second-best dot product per row (forward) and per column
    // (backward), over blocks of rows so the dot matrix stays small.
    std::vector<TwoNearest> rows(d1.rows()), cols(d2.rows());
    const auto band = guide ? std::make_unique<BandMask>(*guide) : nullptr;
    // About 1 MB of dot products a block: cache-sized (a 1024-row block of
    // 16k columns, 64 MB, ran 2x slower per product than 8 MB blocks).
    const Eigen::Index kBlock =
        std::max<Eigen::Index>(16, (1 << 18) / d2.rows());
    for (Eigen::Index start = 0; start < d1.rows(); start += kBlock) {
      const Eigen::Index count = std::min(kBlock, d1.rows() - start);
      Eigen::MatrixXf dots =
          d1.middleRows(start, count).cast<float>() * b.transpose();
      if (band) band->Mask(start, &dots);
      for (Eigen::Index j = 0; j < dots.cols(); ++j) {
        for (Eigen::Index r = 0; r < count; ++r) {
          const float d = dots(r, j);
          if (d < 0) continue;  // outside the epipolar band
          rows[start + r].Add(d, static_cast<int>(j));
          cols[j].Add(d, static_cast<int>(start + r));
        }
      }
    }
    return MatchesFromNeighbours(options_, rows, cols);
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
