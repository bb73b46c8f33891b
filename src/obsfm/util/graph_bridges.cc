#include "obsfm/util/graph_bridges.h"

#include <algorithm>
#include <stdexcept>

namespace obsfm {
namespace {

struct Frame {
  uint32_t vertex;
  size_t parent_edge;  // SIZE_MAX at a root
  size_t next = 0;     // the next adjacency to look at
};

}  // namespace

GraphBridges FindBridges(
    size_t num_vertices,
    const std::vector<std::pair<uint32_t, uint32_t>>& edges) {
  std::vector<std::vector<std::pair<uint32_t, size_t>>> adjacent(num_vertices);
  for (size_t e = 0; e < edges.size(); ++e) {
    const auto [a, b] = edges[e];
    if (a >= num_vertices || b >= num_vertices) {
      throw std::out_of_range("FindBridges: an edge names no vertex");
    }
    if (a == b) continue;
    adjacent[a].push_back({b, e});
    adjacent[b].push_back({a, e});
  }
  GraphBridges result;
  const size_t unseen = SIZE_MAX;
  std::vector<size_t> entry(num_vertices, unseen), low(num_vertices);
  std::vector<Frame> stack;
  for (uint32_t root = 0; root < num_vertices; ++root) {
    if (entry[root] != unseen) continue;
    const size_t component_begin = result.preorder.size();
    const size_t first_bridge = result.bridges.size();
    entry[root] = low[root] = result.preorder.size();
    result.preorder.push_back(root);
    stack.push_back({root, SIZE_MAX});
    while (!stack.empty()) {
      Frame& top = stack.back();
      if (top.next < adjacent[top.vertex].size()) {
        const auto [w, e] = adjacent[top.vertex][top.next++];
        if (e == top.parent_edge) continue;
        if (entry[w] != unseen) {
          low[top.vertex] = std::min(low[top.vertex], entry[w]);
          continue;
        }
        entry[w] = low[w] = result.preorder.size();
        result.preorder.push_back(w);
        stack.push_back({w, e});
        continue;
      }
      const Frame done = top;
      stack.pop_back();
      if (stack.empty()) break;
      const uint32_t parent = stack.back().vertex;
      low[parent] = std::min(low[parent], low[done.vertex]);
      if (low[done.vertex] > entry[parent]) {
        GraphBridges::Bridge bridge;
        bridge.edge = done.parent_edge;
        bridge.side = {entry[done.vertex], result.preorder.size()};
        result.bridges.push_back(bridge);
      }
    }
    for (size_t k = first_bridge; k < result.bridges.size(); ++k) {
      result.bridges[k].component = {component_begin, result.preorder.size()};
    }
  }
  return result;
}

}  // namespace obsfm
