#include "obsfm/matching/matcher.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <opencv2/core/eigen.hpp>
#include <opencv2/flann.hpp>
#include <stdexcept>
#include <vector>

namespace obsfm {
namespace {

struct Best {
  float first = -1, second = -1;
  int index = -1;
  void Add(float d, int j) {
    if (d > first) {
      second = first;
      first = d;
      index = j;
    } else if (d > second) {
      second = d;
    }
  }
};

// The best neighbour's index, or -1 when it fails the distance or the ratio
// test (on angular distances, as COLMAP).
int Accept(const MatchingOptions& options, const Best& b,
           Eigen::Index candidates) {
  constexpr float kUnit = 512.0f * 512.0f;
  if (b.index < 0) return -1;
  const double dist1 = std::acos(std::clamp(b.first / kUnit, -1.0f, 1.0f));
  const double dist2 = std::acos(std::clamp(b.second / kUnit, -1.0f, 1.0f));
  if (dist1 > options.max_distance) return -1;
  if (candidates > 1 && dist1 >= options.max_ratio * dist2) return -1;
  return b.index;
}

// Forward and backward bests to matches (cross check as COLMAP).
FeatureMatches MatchesFromBests(const MatchingOptions& options,
                                const std::vector<Best>& rows,
                                const std::vector<Best>& cols) {
  FeatureMatches matches;
  for (size_t i = 0; i < rows.size(); ++i) {
    const int j = Accept(options, rows[i], cols.size());
    if (j < 0) continue;
    if (options.cross_check &&
        Accept(options, cols[j], rows.size()) != static_cast<int>(i)) {
      continue;
    }
    matches.push_back({static_cast<uint32_t>(i), static_cast<uint32_t>(j)});
  }
  return matches;
}

// Approximate nearest neighbours of each row of `queries` among `data`
// (FLANN randomised kd-trees, COLMAP 3.8's CPU matcher: 4 trees, 128
// leaves checked), with exact dot products for the two candidates.
std::vector<Best> FlannBests(const FeatureDescriptors& queries,
                             const FeatureDescriptors& data,
                             const MatchingOptions& options) {
  std::vector<Best> bests(queries.rows());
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
      return MatchesFromBests(options_, FlannBests(d1, d2, options_),
                              FlannBests(d2, d1, options_));
    }
    const Eigen::MatrixXf b = d2.cast<float>();
    // Best and second-best dot product per row (forward) and per column
    // (backward), over blocks of rows so the dot matrix stays small.
    std::vector<Best> rows(d1.rows()), cols(d2.rows());
    // About 1 MB of dot products a block: cache-sized (a 1024-row block of
    // 16k columns, 64 MB, ran 2x slower per product than 8 MB blocks).
    const Eigen::Index kBlock =
        std::max<Eigen::Index>(16, (1 << 18) / d2.rows());
    for (Eigen::Index start = 0; start < d1.rows(); start += kBlock) {
      const Eigen::Index count = std::min(kBlock, d1.rows() - start);
      Eigen::MatrixXf dots =
          d1.middleRows(start, count).cast<float>() * b.transpose();
      if (guide) MaskOutsideBand(*guide, start, &dots);
      for (Eigen::Index j = 0; j < dots.cols(); ++j) {
        for (Eigen::Index r = 0; r < count; ++r) {
          const float d = dots(r, j);
          if (d < 0) continue;  // outside the epipolar band
          rows[start + r].Add(d, static_cast<int>(j));
          cols[j].Add(d, static_cast<int>(start + r));
        }
      }
    }
    return MatchesFromBests(options_, rows, cols);
  }

 private:
  // Sets the dot products of candidates off the epipolar band to -1.
  static void MaskOutsideBand(const EpipolarGuide& guide, Eigen::Index start,
                              Eigen::MatrixXf* dots) {
    for (Eigen::Index r = 0; r < dots->rows(); ++r) {
      const Eigen::Vector2d& x = guide.points1.at(start + r);
      Eigen::Vector3d line = guide.E * Eigen::Vector3d(x.x(), x.y(), 1.0);
      const double norm = line.head<2>().norm();
      if (norm <= 0) continue;
      line /= norm;
      for (Eigen::Index j = 0; j < dots->cols(); ++j) {
        const Eigen::Vector2d& y = guide.points2[j];
        if (std::abs(line.x() * y.x() + line.y() * y.y() + line.z()) >
            guide.max_distance) {
          (*dots)(r, j) = -1;
        }
      }
    }
  }
};

}  // namespace

void MatchingOptions::Check() const {
  if (!(max_ratio > 0 && max_ratio <= 1)) {
    throw std::invalid_argument("max_ratio must lie in (0, 1]");
  }
  if (!(max_distance > 0))
    throw std::invalid_argument("max_distance must be > 0");
  if (flann_min_features < 0 || flann_trees < 1 || flann_checks < 1) {
    throw std::invalid_argument(
        "flann_min_features must be >= 0, flann_trees and flann_checks >= 1");
  }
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
