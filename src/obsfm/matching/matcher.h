#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "obsfm/feature/sift.h"
#include "obsfm/matching/descriptor_products.h"
#include "obsfm/scene/features.h"

namespace obsfm {

// Descriptor matching with COLMAP 3.8's defaults (SiftMatchingOptions).
struct MatchingOptions {
  // Backend and device (`--backend`, `--device`; ComputeRegistry).
  ComputeRequest compute;
  double max_ratio = 0.8;     // Lowe's ratio on angular descriptor distance
  double max_distance = 0.7;  // radians between unit descriptors
  bool cross_check = true;
  // The most matches a pair keeps, the first in row order (COLMAP 3.8's
  // max_num_matches). Every descriptor takes part: nothing is truncated.
  int max_num_matches = 32768;
  // CPU: the kernel of the exact dot products (descriptor_products.h).
  DotKernel dot_kernel = DotKernel::kAuto;
  // CPU: when both images have at least this many features (and no guide),
  // approximate neighbours from FLANN kd-trees as COLMAP 3.8 instead of
  // every exact product (0: always exact). The exact products are faster
  // at every size on a CPU with AVX2 (tools/bench/obsfm_bench_matching).
  int flann_min_features = 0;
  int flann_trees = 4;     // randomised kd-trees (COLMAP 3.8)
  int flann_checks = 128;  // leaves visited per query (COLMAP 3.8)

  void Check() const;  // throws std::invalid_argument
};

// Beyond the paper: the epipolar geometry of the prior poses restricts the
// candidates. A candidate (i, j) is considered only when point j lies within
// max_distance of the epipolar line E x_i of point i; points are undistorted
// normalised coordinates, so max_distance is about an angle in radians.
// Every backend evaluates the band in float with the same operations
// (shaders/include/match_numerics.h), so they mask the same candidates.
struct EpipolarGuide {
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();  // cam2_from_cam1 essential
  std::vector<Eigen::Vector2d> points1, points2;
  double max_distance = 0.05;

  // E (row-major) and max_distance squared as every backend's band test
  // takes them (match_numerics.h).
  struct FloatBand {
    float e[9];
    float max_distance_sq;
  };
  FloatBand AsFloat() const {
    FloatBand band;
    for (int k = 0; k < 9; ++k) band.e[k] = static_cast<float>(E(k / 3, k % 3));
    const float d = static_cast<float>(max_distance);
    band.max_distance_sq = d * d;
    return band;
  }
};

class FeatureMatcher {
 public:
  virtual ~FeatureMatcher() = default;
  // As FeatureExtractor::Create, through ComputeRegistry::Default(): `auto`
  // takes a GPU backend that implements matching, else the CPU; an explicit
  // backend that cannot serve throws std::runtime_error saying why.
  static std::unique_ptr<FeatureMatcher> Create(const MatchingOptions& options);
  virtual ComputeBackend backend() const = 0;
  // Matches of descriptors1 to descriptors2 (idx1 into the first).
  // Within the epipolar band of `guide` when given.
  virtual FeatureMatches Match(const FeatureDescriptors& descriptors1,
                               const FeatureDescriptors& descriptors2,
                               const EpipolarGuide* guide = nullptr) const = 0;

  // One pair of a batch; the caller owns what it points to. Keys name the
  // images (>= 0) so that a GPU backend keeps their descriptors on the
  // device from one batch to the next: a key must always come with the
  // same descriptors (-1: not kept).
  struct Task {
    int64_t key1 = -1, key2 = -1;
    const FeatureDescriptors* descriptors1 = nullptr;
    const FeatureDescriptors* descriptors2 = nullptr;
    const EpipolarGuide* guide = nullptr;
  };
  // Matches of each task, as Match gives them; a GPU backend runs the
  // whole batch in one submission. Safe to call from several threads.
  virtual std::vector<FeatureMatches> MatchBatch(
      const std::vector<Task>& tasks) const;
  // Pairs a MatchBatch call should carry (1: the CPU, which the caller
  // runs pair by pair on its threads).
  virtual int batch_size() const { return 1; }

 protected:
  explicit FeatureMatcher(const MatchingOptions& options) : options_(options) {}
  MatchingOptions options_;
};

}  // namespace obsfm
