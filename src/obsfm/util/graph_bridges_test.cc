#include "obsfm/util/graph_bridges.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

namespace obsfm {
namespace {

std::set<uint32_t> Vertices(const GraphBridges& g,
                            const GraphBridges::Range& range) {
  return {g.preorder.begin() + range.begin, g.preorder.begin() + range.end};
}

// Two triangles joined by the path 2-3-4; a doubled edge 7-8; vertex 9
// alone with a self-loop. By hand: the bridges are 2-3 and 3-4 only.
TEST(GraphBridges, TwoTrianglesJoinedByAPath) {
  const std::vector<std::pair<uint32_t, uint32_t>> edges = {
      {0, 1}, {1, 2}, {2, 0}, {2, 3}, {3, 4}, {4, 5},
      {5, 6}, {6, 4}, {7, 8}, {8, 7}, {9, 9}};
  const GraphBridges g = FindBridges(10, edges);
  ASSERT_EQ(g.preorder.size(), 10u);
  EXPECT_EQ(std::set<uint32_t>(g.preorder.begin(), g.preorder.end()).size(),
            10u);
  std::map<size_t, std::set<uint32_t>> side;
  for (const GraphBridges::Bridge& b : g.bridges) {
    side[b.edge] = Vertices(g, b.side);
    EXPECT_EQ(Vertices(g, b.component),
              (std::set<uint32_t>{0, 1, 2, 3, 4, 5, 6}));
    EXPECT_TRUE(b.component.Contains(b.side));
  }
  ASSERT_EQ(side.size(), 2u);
  // The search starts at vertex 0: the far side of each is beyond it.
  EXPECT_EQ(side.at(3), (std::set<uint32_t>{3, 4, 5, 6}));
  EXPECT_EQ(side.at(4), (std::set<uint32_t>{4, 5, 6}));
}

// A path of 200000 vertices (no recursion to overflow): every edge a
// bridge, the side of edge k the vertices after it.
TEST(GraphBridges, ALongPathIsAllBridges) {
  const uint32_t n = 200000;
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (uint32_t i = 0; i + 1 < n; ++i) edges.push_back({i, i + 1});
  const GraphBridges g = FindBridges(n, edges);
  ASSERT_EQ(g.bridges.size(), n - 1);
  for (const GraphBridges::Bridge& b : g.bridges) {
    EXPECT_EQ(b.side.size(), n - 1 - b.edge);
    EXPECT_EQ(g.preorder[b.side.begin], b.edge + 1);
    EXPECT_EQ(b.component.size(), n);
  }
}

TEST(GraphBridges, ACycleHasNone) {
  const GraphBridges g = FindBridges(4, {{0, 1}, {1, 2}, {2, 3}, {3, 0}});
  EXPECT_TRUE(g.bridges.empty());
  EXPECT_THROW(FindBridges(2, {{0, 2}}), std::out_of_range);
}

}  // namespace
}  // namespace obsfm
