#include "obsfm/graph/partition.h"

#include <algorithm>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/cuthill_mckee_ordering.hpp>
#include <map>
#include <set>
#include <stdexcept>

namespace obsfm {
namespace {

using Graph = boost::adjacency_list<
    boost::vecS, boost::vecS, boost::undirectedS,
    boost::property<boost::vertex_color_t, boost::default_color_type,
                    boost::property<boost::vertex_degree_t, int>>>;

// Each image's position in the reverse Cuthill-McKee order of the graph.
std::map<int64_t, size_t> ReverseCuthillMcKee(
    const std::vector<std::pair<int64_t, int64_t>>& pairs) {
  std::map<int64_t, size_t> vertex;
  for (const auto& [a, b] : pairs) {
    vertex.emplace(a, vertex.size());
    vertex.emplace(b, vertex.size());
  }
  Graph graph(vertex.size());
  for (const auto& [a, b] : pairs) {
    boost::add_edge(vertex[a], vertex[b], graph);
  }
  std::vector<size_t> order(vertex.size());
  boost::cuthill_mckee_ordering(graph, order.rbegin(),
                                boost::get(boost::vertex_color, graph),
                                boost::make_degree_map(graph));
  std::vector<size_t> position(vertex.size());
  for (size_t i = 0; i < order.size(); ++i) position[order[i]] = i;
  std::map<int64_t, size_t> out;
  for (const auto& [image, v] : vertex) out[image] = position[v];
  return out;
}

}  // namespace

PairPartition PartitionPairs(
    const std::vector<std::pair<int64_t, int64_t>>& pairs, int parts) {
  if (parts < 1) throw std::invalid_argument("PartitionPairs: parts >= 1");
  const std::map<int64_t, size_t> position = ReverseCuthillMcKee(pairs);
  // Pairs by (earlier position, later position); ties by input order.
  std::vector<std::pair<std::pair<size_t, size_t>, size_t>> keyed;
  for (size_t i = 0; i < pairs.size(); ++i) {
    size_t p = position.at(pairs[i].first), q = position.at(pairs[i].second);
    if (p > q) std::swap(p, q);
    keyed.push_back({{p, q}, i});
  }
  std::sort(keyed.begin(), keyed.end());
  PairPartition partition;
  partition.pairs_of_part.resize(parts);
  // Cuts fall between images (an image's first pairs stay on one part)
  // at the nearest multiple of the even share.
  const double share = static_cast<double>(pairs.size()) / parts;
  size_t part = 0;
  for (size_t k = 0; k < keyed.size(); ++k) {
    const bool new_image =
        k == 0 || keyed[k].first.first != keyed[k - 1].first.first;
    while (new_image && part + 1 < static_cast<size_t>(parts) &&
           k >= (part + 1) * share) {
      ++part;
    }
    partition.pairs_of_part[part].push_back(keyed[k].second);
  }
  std::map<int64_t, std::set<size_t>> parts_of_image;
  for (size_t p = 0; p < partition.pairs_of_part.size(); ++p) {
    for (const size_t i : partition.pairs_of_part[p]) {
      parts_of_image[pairs[i].first].insert(p);
      parts_of_image[pairs[i].second].insert(p);
    }
  }
  for (const auto& [image, set] : parts_of_image) {
    partition.images_shared += set.size() > 1;
  }
  return partition;
}

}  // namespace obsfm
