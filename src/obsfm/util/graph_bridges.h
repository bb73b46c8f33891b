#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace obsfm {

// The bridges of an undirected graph: the edges whose removal splits their
// connected component. The vertices are numbered depth first, one
// component after another; the two sides of a bridge are then ranges of
// that order: `side` the vertices beyond it, the rest of `component` the
// others.
struct GraphBridges {
  struct Range {
    size_t begin = 0, end = 0;  // into preorder
    size_t size() const { return end - begin; }
    bool Contains(const Range& other) const {
      return begin <= other.begin && other.end <= end;
    }
  };
  struct Bridge {
    size_t edge = 0;  // index into the edges
    Range side, component;
  };
  std::vector<uint32_t> preorder;  // every vertex once
  std::vector<Bridge> bridges;
};

// Tarjan's low-link search, iterative (a chain of thousands of images must
// not overflow the stack). Parallel edges are not bridges; self-loops are
// ignored. Linear in vertices and edges.
GraphBridges FindBridges(
    size_t num_vertices,
    const std::vector<std::pair<uint32_t, uint32_t>>& edges);

}  // namespace obsfm
