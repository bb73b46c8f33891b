#include "obsfm/pairs/spatial_pairs.h"

#include <algorithm>
#include <nanoflann.hpp>
#include <stdexcept>

namespace obsfm {
namespace {

struct PositionCloud {
  std::vector<Eigen::Vector3d> points;
  size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(size_t i, size_t dim) const { return points[i][dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

}  // namespace

void KnnPairOptions::Check() const {
  if (max_num_neighbors < 1) {
    throw std::invalid_argument("max_num_neighbors must be >= 1");
  }
  if (!(max_distance > 0))
    throw std::invalid_argument("max_distance must be > 0");
}

std::vector<ImagePair> KnnPairs(const std::vector<Eigen::Vector3d>& positions,
                                const KnnPairOptions& options) {
  options.Check();
  const uint32_t n = static_cast<uint32_t>(positions.size());
  if (n < 2) return {};
  PositionCloud cloud{positions};
  if (options.ignore_z) {
    for (auto& p : cloud.points) p.z() = 0;
  }
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<
      nanoflann::L2_Simple_Adaptor<double, PositionCloud>, PositionCloud, 3,
      uint32_t>;
  const Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  const uint32_t k = std::min<uint32_t>(n, options.max_num_neighbors + 1);
  const double max_sq = options.max_distance * options.max_distance;
  std::vector<uint32_t> indices(k);
  std::vector<double> distances(k);
  std::vector<ImagePair> pairs;
  pairs.reserve(static_cast<size_t>(n) * options.max_num_neighbors);
  for (uint32_t i = 0; i < n; ++i) {
    const size_t got = tree.knnSearch(cloud.points[i].data(), k, indices.data(),
                                      distances.data());
    int taken = 0;
    for (size_t r = 0; r < got && taken < options.max_num_neighbors; ++r) {
      if (indices[r] == i) continue;
      if (distances[r] > max_sq) break;
      pairs.emplace_back(std::min(i, indices[r]), std::max(i, indices[r]));
      ++taken;
    }
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

std::vector<ImagePair> ExhaustivePairs(uint32_t n) {
  std::vector<ImagePair> pairs;
  pairs.reserve(static_cast<size_t>(n) * (n > 0 ? n - 1 : 0) / 2);
  for (uint32_t i = 0; i < n; ++i) {
    for (uint32_t j = i + 1; j < n; ++j) pairs.emplace_back(i, j);
  }
  return pairs;
}

}  // namespace obsfm
