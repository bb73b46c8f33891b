#include "obsfm/matching/matcher.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace obsfm {
namespace {

// Brute force on the CPU: one float matrix product for all dot products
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
    FeatureMatches matches;
    if (d1.rows() == 0 || d2.rows() == 0) return matches;
    const Eigen::MatrixXf b = d2.cast<float>();
    // Best and second-best dot product per row (forward) and per column
    // (backward), over blocks of rows so the dot matrix stays small.
    std::vector<Best> rows(d1.rows()), cols(d2.rows());
    constexpr Eigen::Index kBlock = 1024;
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
    for (Eigen::Index i = 0; i < d1.rows(); ++i) {
      const int j = Accept(rows[i], d2.rows());
      if (j < 0) continue;
      if (options_.cross_check && Accept(cols[j], d1.rows()) != i) continue;
      matches.push_back({static_cast<uint32_t>(i), static_cast<uint32_t>(j)});
    }
    return matches;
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

  // The best neighbour's index, or -1 when it fails the distance or the
  // ratio test (on angular distances, as COLMAP).
  int Accept(const Best& b, Eigen::Index candidates) const {
    constexpr float kUnit = 512.0f * 512.0f;
    if (b.index < 0) return -1;
    const double dist1 = std::acos(std::clamp(b.first / kUnit, -1.0f, 1.0f));
    const double dist2 = std::acos(std::clamp(b.second / kUnit, -1.0f, 1.0f));
    if (dist1 > options_.max_distance) return -1;
    if (candidates > 1 && dist1 >= options_.max_ratio * dist2) return -1;
    return b.index;
  }
};

}  // namespace

void MatchingOptions::Check() const {
  if (!(max_ratio > 0 && max_ratio <= 1)) {
    throw std::invalid_argument("max_ratio must lie in (0, 1]");
  }
  if (!(max_distance > 0))
    throw std::invalid_argument("max_distance must be > 0");
}

std::unique_ptr<FeatureMatcher> FeatureMatcher::Create(
    const MatchingOptions& options) {
  options.Check();
  switch (options.backend) {
    case ComputeBackend::kAuto:
    case ComputeBackend::kCpu:
      return std::make_unique<BruteForceMatcher>(options);
    case ComputeBackend::kVulkan:
    case ComputeBackend::kOpenCl:
      throw std::runtime_error(
          "the " + BackendName(options.backend) +
          " matching backend is not available in this build");
  }
  return nullptr;
}

}  // namespace obsfm
