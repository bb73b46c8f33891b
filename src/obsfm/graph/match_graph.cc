#include "obsfm/graph/match_graph.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "obsfm/util/union_find.h"

namespace obsfm {
namespace {

bool StrongerFirst(const GraphEdge& a, const GraphEdge& b) {
  if (a.weight != b.weight) return a.weight > b.weight;
  return a.i != b.i ? a.i < b.i : a.j < b.j;
}

// Compressed adjacency: neighbours of v are entries [offset[v], offset[v+1]).
struct Adjacency {
  std::vector<uint32_t> offset;
  std::vector<uint32_t> neighbor;
  std::vector<float> weight;

  Adjacency(uint32_t n, const std::vector<GraphEdge>& edges)
      : offset(n + 1, 0) {
    for (const auto& e : edges) {
      ++offset[e.i + 1];
      ++offset[e.j + 1];
    }
    for (uint32_t v = 0; v < n; ++v) offset[v + 1] += offset[v];
    neighbor.resize(offset[n]);
    weight.resize(offset[n]);
    std::vector<uint32_t> fill(offset.begin(), offset.end() - 1);
    for (const auto& e : edges) {
      neighbor[fill[e.i]] = e.j;
      weight[fill[e.i]++] = e.weight;
      neighbor[fill[e.j]] = e.i;
      weight[fill[e.j]++] = e.weight;
    }
  }
};

}  // namespace

void MatchGraphOptions::Check() const {
  if (!(weight_ratio >= 0 && weight_ratio <= 1)) {
    throw std::invalid_argument("weight_ratio (R_w) must lie in [0, 1]");
  }
  if (!(eigenvalue_ratio >= 1)) {
    throw std::invalid_argument("eigenvalue_ratio (R_e) must be >= 1");
  }
  if (!(expansion_angle_deg > 0 && expansion_angle_deg <= 90)) {
    throw std::invalid_argument(
        "expansion_angle_deg (alpha) must lie in (0, 90]");
  }
  if (expansion_threshold < 1) {
    throw std::invalid_argument("expansion_threshold (T_e) must be >= 1");
  }
}

std::vector<GraphEdge> WeightEdges(const std::vector<CandidatePair>& pairs,
                                   double weight_ratio, bool soc_only,
                                   double area_max) {
  size_t count = 0;
  if (area_max <= 0) {
    for (const auto& p : pairs) {
      if (soc_only && !p.soc) continue;
      area_max = std::max<double>(area_max, p.area);
    }
  }
  for (const auto& p : pairs) count += !soc_only || p.soc;
  std::vector<GraphEdge> edges;
  edges.reserve(count);
  for (const auto& p : pairs) {
    if (soc_only && !p.soc) continue;
    const double w_area = area_max > 0 ? p.area / area_max : 0.0;
    const double w_angle =
        p.angle_deg <= 90 ? std::cos(p.angle_deg * M_PI / 180.0) : 0.0;
    edges.push_back({p.i, p.j,
                     static_cast<float>(weight_ratio * w_area +
                                        (1 - weight_ratio) * w_angle)});
  }
  return edges;
}

namespace {

// Filter-Kruskal (Osipov, Sanders, Singler 2009): partition around a pivot,
// solve the heavier part, drop lighter edges whose ends are already joined,
// then solve what is left. Same forest as Kruskal with a full sort, but most
// of the light edges of a dense local graph are filtered and never sorted.
// Plain Kruskal on a range: sort strongest first, join.
void SortAndJoin(std::vector<GraphEdge>::iterator begin,
                 std::vector<GraphEdge>::iterator end, UnionFind& sets,
                 std::vector<GraphEdge>& forest, size_t max_edges) {
  std::sort(begin, end, StrongerFirst);
  for (auto it = begin; it != end && forest.size() < max_edges; ++it) {
    if (sets.Union(it->i, it->j)) forest.push_back(*it);
  }
}

void FilterKruskal(std::vector<GraphEdge>::iterator begin,
                   std::vector<GraphEdge>::iterator end, UnionFind& sets,
                   std::vector<GraphEdge>& forest, size_t max_edges) {
  if (forest.size() >= max_edges || begin == end) return;
  if (end - begin < 4096)
    return SortAndJoin(begin, end, sets, forest, max_edges);
  // Median of three as the pivot, compared with the full (weight, i, j)
  // order so that ties split deterministically.
  GraphEdge candidates[3] = {*begin, *(begin + (end - begin) / 2), *(end - 1)};
  std::sort(candidates, candidates + 3, StrongerFirst);
  const GraphEdge pivot = candidates[1];
  const auto split = std::partition(begin, end, [&](const GraphEdge& e) {
    return !StrongerFirst(pivot, e);  // e at least as strong as the pivot
  });
  if (split == end) {  // only with repeated edges: no progress, just sort
    return SortAndJoin(begin, end, sets, forest, max_edges);
  }
  FilterKruskal(begin, split, sets, forest, max_edges);
  const auto kept = std::partition(split, end, [&](const GraphEdge& e) {
    return sets.Find(e.i) != sets.Find(e.j);
  });
  FilterKruskal(split, kept, sets, forest, max_edges);
}

}  // namespace

std::vector<GraphEdge> MaximumSpanningForest(uint32_t n,
                                             std::vector<GraphEdge> edges,
                                             std::vector<GraphEdge> fallback) {
  UnionFind sets(n);
  std::vector<GraphEdge> forest;
  const size_t max_edges = n > 0 ? n - 1 : 0;
  forest.reserve(max_edges);
  FilterKruskal(edges.begin(), edges.end(), sets, forest, max_edges);
  FilterKruskal(fallback.begin(), fallback.end(), sets, forest, max_edges);
  return forest;
}

Components ConnectedComponents(uint32_t n,
                               const std::vector<GraphEdge>& edges) {
  UnionFind sets(n);
  for (const auto& e : edges) sets.Union(e.i, e.j);
  std::vector<uint32_t> root_size(n, 0);
  for (uint32_t v = 0; v < n; ++v) ++root_size[sets.Find(v)];
  // Order components by size (descending), then by smallest vertex.
  std::vector<uint32_t> roots;
  for (uint32_t v = 0; v < n; ++v) {
    if (sets.Find(v) == v) roots.push_back(v);
  }
  std::vector<uint32_t> first(n, UINT32_MAX);
  for (uint32_t v = n; v-- > 0;) first[sets.Find(v)] = v;
  std::sort(roots.begin(), roots.end(), [&](uint32_t a, uint32_t b) {
    if (root_size[a] != root_size[b]) return root_size[a] > root_size[b];
    return first[a] < first[b];
  });
  std::vector<uint32_t> index_of(n, 0);
  Components components;
  for (uint32_t c = 0; c < roots.size(); ++c) {
    index_of[roots[c]] = c;
    components.sizes.push_back(root_size[roots[c]]);
  }
  components.label.resize(n);
  for (uint32_t v = 0; v < n; ++v) components.label[v] = index_of[sets.Find(v)];
  return components;
}

std::vector<GraphEdge> MstExpansion(
    const std::vector<Eigen::Vector2d>& positions,
    const std::vector<GraphEdge>& tcn, const std::vector<GraphEdge>& forest,
    const MatchGraphOptions& options) {
  options.Check();
  const uint32_t n = static_cast<uint32_t>(positions.size());
  const Adjacency candidates(n, tcn);
  std::vector<std::vector<uint32_t>> connected(n);
  for (const auto& e : forest) {
    connected[e.i].push_back(e.j);
    connected[e.j].push_back(e.i);
  }
  std::vector<GraphEdge> result = forest;
  const double cos_alpha = std::cos(options.expansion_angle_deg * M_PI / 180.0);
  const int wanted = options.expansion_threshold;

  // Region of a neighbour: +1 or -1 inside a cone around +/- the expansion
  // direction, 0 outside both.
  auto region = [&](uint32_t v, uint32_t u, const Eigen::Vector2d& ve) {
    const Eigen::Vector2d d = positions[u] - positions[v];
    const double norm = d.norm();
    if (norm <= 0) return 0;
    const double c = d.dot(ve) / norm;
    return c >= cos_alpha ? 1 : (c <= -cos_alpha ? -1 : 0);
  };

  std::vector<std::pair<float, uint32_t>> region_candidates[2];
  for (uint32_t v = 0; v < n; ++v) {
    const auto& neighbors = connected[v];
    if (neighbors.empty()) continue;
    // (1) Expansion direction from the local covariance.
    Eigen::Vector2d mean = positions[v];
    for (uint32_t u : neighbors) mean += positions[u];
    mean /= static_cast<double>(neighbors.size() + 1);
    Eigen::Matrix2d covariance =
        (positions[v] - mean) * (positions[v] - mean).transpose();
    for (uint32_t u : neighbors) {
      covariance += (positions[u] - mean) * (positions[u] - mean).transpose();
    }
    covariance /= static_cast<double>(neighbors.size() + 1);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(covariance);
    const double ev_min = eig.eigenvalues()(0), ev_max = eig.eigenvalues()(1);
    if (ev_max <= options.eigenvalue_ratio * ev_min) continue;
    const Eigen::Vector2d ve = eig.eigenvectors().col(0);

    // (2) Existing connections per expansion region.
    int existing[2] = {0, 0};
    for (uint32_t u : neighbors) {
      const int r = region(v, u, ve);
      if (r != 0) ++existing[r > 0 ? 0 : 1];
    }
    if (existing[0] >= wanted && existing[1] >= wanted) continue;

    // (3) Candidates: TCN neighbours in a region, not yet connected.
    region_candidates[0].clear();
    region_candidates[1].clear();
    for (uint32_t k = candidates.offset[v]; k < candidates.offset[v + 1]; ++k) {
      const uint32_t u = candidates.neighbor[k];
      const int r = region(v, u, ve);
      if (r == 0 || existing[r > 0 ? 0 : 1] >= wanted) continue;
      if (std::find(neighbors.begin(), neighbors.end(), u) != neighbors.end()) {
        continue;
      }
      region_candidates[r > 0 ? 0 : 1].push_back({candidates.weight[k], u});
    }
    // (4) Strongest candidates first, until each region holds T_e.
    for (int r = 0; r < 2; ++r) {
      auto& list = region_candidates[r];
      std::sort(list.begin(), list.end(), [](const auto& a, const auto& b) {
        return a.first != b.first ? a.first > b.first : a.second < b.second;
      });
      for (size_t c = 0; c < list.size() && existing[r] < wanted; ++c) {
        const uint32_t u = list[c].second;
        connected[v].push_back(u);
        connected[u].push_back(v);
        result.push_back({std::min(u, v), std::max(u, v), list[c].first});
        ++existing[r];
      }
    }
  }
  return result;
}

}  // namespace obsfm
