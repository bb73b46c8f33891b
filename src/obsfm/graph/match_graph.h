#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "obsfm/pairs/src_intertest.h"

namespace obsfm {

struct GraphEdge {
  uint32_t i = 0, j = 0;  // i < j
  float weight = 0;
};

struct MatchGraphOptions {
  double weight_ratio = 0.6;        // R_w of Eq. 5
  double eigenvalue_ratio = 3.0;    // R_e of Eq. 8
  double expansion_angle_deg = 45;  // alpha: half-angle of expansion regions
  int expansion_threshold = 1;      // T_e: connections wanted per region

  void Check() const;  // throws std::invalid_argument
};

// Edge weights of Eq. 5-7: w = R_w * area / area_max + (1 - R_w) * w_angle,
// w_angle = cos(angle) up to 90 degrees, else 0; area_max over `pairs`
// unless given (> 0). `soc_only`: only the pairs that pass SOC.
std::vector<GraphEdge> WeightEdges(const std::vector<CandidatePair>& pairs,
                                   double weight_ratio, bool soc_only = false,
                                   double area_max = 0);

// Kruskal's maximum spanning tree of each connected component (a spanning
// forest when the graph is disconnected). Ties broken by (i, j) so the
// result is deterministic. `fallback` edges are considered only after all of
// `edges`, whatever their weight: they join what `edges` leaves apart.
std::vector<GraphEdge> MaximumSpanningForest(
    uint32_t num_vertices, std::vector<GraphEdge> edges,
    std::vector<GraphEdge> fallback = {});

struct Components {
  std::vector<uint32_t> label;  // component of each vertex, 0 = largest
  std::vector<uint32_t> sizes;  // descending
};
Components ConnectedComponents(uint32_t num_vertices,
                               const std::vector<GraphEdge>& edges);

// MST-Expansion (Section 3.3, Algorithm 2). Starting from the spanning
// forest, each vertex in index order: (1) takes the eigenvectors of the
// covariance of its own and its current neighbours' ground positions, skips
// when ev_max <= R_e * ev_min, else the expansion direction is the minor
// eigenvector; (2) counts its current connections in the two expansion
// regions, the cones of half-angle alpha around +/- that direction, and skips
// when both hold T_e; (3) takes as candidates its TCN neighbours in each
// region that are not yet connected, strongest weight first (the text's
// descending order; Algorithm 2's "ascending" is a misprint); (4) connects
// candidates until each region holds T_e connections. Edges added for one
// vertex count for the vertices after it. A vertex with no connection yet
// has no direction and is skipped. Returns the forest plus the added edges.
std::vector<GraphEdge> MstExpansion(
    const std::vector<Eigen::Vector2d>& positions,
    const std::vector<GraphEdge>& tcn, const std::vector<GraphEdge>& forest,
    const MatchGraphOptions& options);

}  // namespace obsfm
