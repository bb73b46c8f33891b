#include "obsfm/graph/match_graph.h"

#include <gtest/gtest.h>

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/kruskal_min_spanning_tree.hpp>
#include <cmath>
#include <random>
#include <set>

namespace obsfm {
namespace {

using EdgeSet = std::set<std::pair<uint32_t, uint32_t>>;

EdgeSet Edges(const std::vector<GraphEdge>& edges) {
  EdgeSet out;
  for (const auto& e : edges) out.emplace(e.i, e.j);
  return out;
}

TEST(MatchGraph, WeightsOfEquations5To7) {
  std::vector<CandidatePair> pairs(3);
  pairs[0].i = 0, pairs[0].j = 1, pairs[0].area = 100, pairs[0].angle_deg = 0;
  pairs[1].i = 1, pairs[1].j = 2, pairs[1].area = 50, pairs[1].angle_deg = 60;
  pairs[2].i = 0, pairs[2].j = 2, pairs[2].area = 25, pairs[2].angle_deg = 120;
  const auto w = WeightEdges(pairs, 0.6);
  EXPECT_NEAR(w[0].weight, 0.6 * 1.0 + 0.4 * 1.0, 1e-6);
  EXPECT_NEAR(w[1].weight, 0.6 * 0.5 + 0.4 * 0.5, 1e-6);  // cos 60 = 0.5
  EXPECT_NEAR(w[2].weight, 0.6 * 0.25 + 0.0, 1e-6);       // beyond 90: 0
  // Only SOC pairs, with their own area_max.
  pairs[1].soc = pairs[2].soc = 1;
  const auto reduced = WeightEdges(pairs, 1.0, /*soc_only=*/true);
  ASSERT_EQ(reduced.size(), 2u);
  EXPECT_NEAR(reduced[0].weight, 1.0, 1e-6);
  EXPECT_NEAR(reduced[1].weight, 0.5, 1e-6);
}

TEST(MatchGraph, SpanningForestMatchesBoostKruskal) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> weight(0, 1);
  for (int trial = 0; trial < 5; ++trial) {
    const uint32_t n = 3000;
    std::vector<GraphEdge> edges;
    std::set<std::pair<uint32_t, uint32_t>> seen;
    std::uniform_int_distribution<uint32_t> vertex(0, n - 1);
    while (edges.size() < 30000) {
      uint32_t a = vertex(rng), b = vertex(rng);
      if (a == b) continue;
      if (a > b) std::swap(a, b);
      if (b > a + 60) continue;  // local, like a flight block
      if (!seen.emplace(a, b).second) continue;
      edges.push_back({a, b, weight(rng)});
    }
    // Boost: minimum spanning tree of the negated weights.
    using Graph =
        boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS,
                              boost::no_property,
                              boost::property<boost::edge_weight_t, double>>;
    Graph g(n);
    for (const auto& e : edges) boost::add_edge(e.i, e.j, -double(e.weight), g);
    std::vector<boost::graph_traits<Graph>::edge_descriptor> tree;
    boost::kruskal_minimum_spanning_tree(g, std::back_inserter(tree));
    EdgeSet expected;
    for (const auto& e : tree) {
      const uint32_t a = boost::source(e, g), b = boost::target(e, g);
      expected.emplace(std::min(a, b), std::max(a, b));
    }
    const auto forest = MaximumSpanningForest(n, edges);
    EXPECT_EQ(Edges(forest), expected);
    EXPECT_EQ(ConnectedComponents(n, forest).sizes.size(),
              ConnectedComponents(n, edges).sizes.size());
  }
}

TEST(MatchGraph, ForestOfADisconnectedGraphAndFallbackEdges) {
  // Two triangles and an isolated vertex.
  const std::vector<GraphEdge> edges = {{0, 1, 0.9f}, {1, 2, 0.8f},
                                        {0, 2, 0.1f}, {3, 4, 0.5f},
                                        {4, 5, 0.6f}, {3, 5, 0.7f}};
  const auto forest = MaximumSpanningForest(7, edges);
  EXPECT_EQ(Edges(forest), (EdgeSet{{0, 1}, {1, 2}, {4, 5}, {3, 5}}));
  const Components c = ConnectedComponents(7, forest);
  EXPECT_EQ(c.sizes, (std::vector<uint32_t>{3, 3, 1}));
  EXPECT_EQ(c.label[0], 0u);
  EXPECT_EQ(c.label[3], 1u);
  EXPECT_EQ(c.label[6], 2u);
  // A strong fallback edge only joins what the main edges leave apart.
  const auto joined = MaximumSpanningForest(
      7, edges, {{2, 3, 0.05f}, {0, 1, 5.0f}, {1, 3, 0.01f}});
  EXPECT_EQ(Edges(joined), (EdgeSet{{0, 1}, {1, 2}, {4, 5}, {3, 5}, {2, 3}}));
}

// Three strips of five images, 10 m apart along the strips and 20 m across.
// TCN: along-strip edges (weight 0.9), across-strip edges (0.5) and
// diagonals (0.3). The MST chains the strips and links them twice; the
// expansion adds the remaining across-strip edges, never a diagonal.
TEST(MatchGraph, ExpansionAddsTheCrossStripEdges) {
  std::vector<Eigen::Vector2d> positions;
  for (int s = 0; s < 3; ++s) {
    for (int k = 0; k < 5; ++k) positions.emplace_back(10.0 * k, 20.0 * s);
  }
  auto id = [](int s, int k) { return static_cast<uint32_t>(5 * s + k); };
  std::vector<GraphEdge> tcn;
  EdgeSet along, across, diagonal;
  for (int s = 0; s < 3; ++s) {
    for (int k = 0; k < 5; ++k) {
      if (k < 4) {
        tcn.push_back({id(s, k), id(s, k + 1), 0.9f});
        along.emplace(id(s, k), id(s, k + 1));
      }
      if (s < 2) {
        tcn.push_back({id(s, k), id(s + 1, k), 0.5f});
        across.emplace(id(s, k), id(s + 1, k));
        for (int d : {-1, 1}) {
          if (k + d < 0 || k + d > 4) continue;
          const uint32_t a = id(s, k), b = id(s + 1, k + d);
          tcn.push_back({std::min(a, b), std::max(a, b), 0.3f});
          diagonal.emplace(std::min(a, b), std::max(a, b));
        }
      }
    }
  }
  const auto mst = MaximumSpanningForest(15, tcn);
  ASSERT_EQ(mst.size(), 14u);
  const EdgeSet mst_edges = Edges(mst);
  for (const auto& e : along) EXPECT_TRUE(mst_edges.count(e));  // 12 along
  const auto expanded = MstExpansion(positions, tcn, mst, MatchGraphOptions());
  const EdgeSet result = Edges(expanded);
  EXPECT_EQ(result.size(), expanded.size());  // no edge twice
  EdgeSet grid = along;
  grid.insert(across.begin(), across.end());
  EXPECT_EQ(result, grid);
}

TEST(MatchGraph, ExpansionSkipsIsotropicNeighbourhoodsAndRespectsTe) {
  // A star: the centre's neighbours surround it evenly, ev_max ~ ev_min.
  std::vector<Eigen::Vector2d> positions = {{0, 0},   {10, 0},  {0, 10},
                                            {-10, 0}, {0, -10}, {7, 7}};
  const std::vector<GraphEdge> tree = {
      {0, 1, 1}, {0, 2, 1}, {0, 3, 1}, {0, 4, 1}};
  std::vector<GraphEdge> tcn = tree;
  tcn.push_back({0, 5, 0.2f});
  MatchGraphOptions options;
  const auto expanded = MstExpansion(positions, tcn, tree, options);
  EXPECT_FALSE(Edges(expanded).count({0, 5}));
  // T_e = 2 on a chain: each region of the middle vertex takes two.
  std::vector<Eigen::Vector2d> line = {{0, 0},   {10, 0},   {20, 0}, {10, 10},
                                       {12, 12}, {10, -10}, {8, -14}};
  const std::vector<GraphEdge> chain = {{0, 1, 1}, {1, 2, 1}};
  const std::vector<GraphEdge> cands = {{0, 1, 1},    {1, 2, 1},
                                        {1, 3, 0.5f}, {1, 4, 0.4f},
                                        {1, 5, 0.5f}, {1, 6, 0.3f}};
  options.expansion_threshold = 2;
  const EdgeSet two = Edges(MstExpansion(line, cands, chain, options));
  EXPECT_TRUE(two.count({1, 3}) && two.count({1, 4}) && two.count({1, 5}) &&
              two.count({1, 6}));
  options.expansion_threshold = 1;
  const EdgeSet one = Edges(MstExpansion(line, cands, chain, options));
  EXPECT_TRUE(one.count({1, 3}) && one.count({1, 5}));
  EXPECT_FALSE(one.count({1, 4}) || one.count({1, 6}));
}

TEST(MatchGraph, OptionsAreChecked) {
  MatchGraphOptions o;
  o.weight_ratio = 1.5;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = MatchGraphOptions();
  o.expansion_threshold = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace obsfm
