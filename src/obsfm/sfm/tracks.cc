#include "obsfm/sfm/tracks.h"

#include <algorithm>
#include <iterator>
#include <set>
#include <unordered_map>

#include "obsfm/util/union_find.h"

namespace obsfm {

namespace {

// The usable pairs whose images both have features, most inliers first.
std::vector<const VerifiedPair*> PairsStrongestFirst(
    const std::map<int64_t, uint32_t>& offset,
    const std::vector<VerifiedPair>& pairs) {
  std::vector<const VerifiedPair*> order;
  for (const VerifiedPair& pair : pairs) {
    if (IsUsableTwoViewConfig(pair.config) && offset.count(pair.image_id1) &&
        offset.count(pair.image_id2)) {
      order.push_back(&pair);
    }
  }
  std::stable_sort(order.begin(), order.end(),
                   [](const auto* a, const auto* b) {
                     return a->inlier_matches.size() > b->inlier_matches.size();
                   });
  return order;
}

// Each feature's matched features (all pairs; sorted), compressed rows.
struct MatchGraph {
  std::vector<uint32_t> begin, neighbours;

  MatchGraph(uint32_t total, const std::map<int64_t, uint32_t>& offset,
             const std::map<int64_t, size_t>& num_features,
             const std::vector<const VerifiedPair*>& pairs)
      : begin(total + 1, 0) {
    ForEachMatch(offset, num_features, pairs, [&](uint32_t a, uint32_t b) {
      ++begin[a + 1];
      ++begin[b + 1];
    });
    for (uint32_t f = 0; f < total; ++f) begin[f + 1] += begin[f];
    neighbours.resize(begin[total]);
    std::vector<uint32_t> fill(begin.begin(), begin.end() - 1);
    ForEachMatch(offset, num_features, pairs, [&](uint32_t a, uint32_t b) {
      neighbours[fill[a]++] = b;
      neighbours[fill[b]++] = a;
    });
    for (uint32_t f = 0; f < total; ++f) {
      std::sort(neighbours.begin() + begin[f],
                neighbours.begin() + begin[f + 1]);
    }
  }

  // A third feature matched to both: the match closes a triangle, which a
  // wrong match (a random pairing) rarely does.
  bool Confirmed(uint32_t a, uint32_t b) const {
    auto i = neighbours.begin() + begin[a],
         ie = neighbours.begin() + begin[a + 1];
    auto j = neighbours.begin() + begin[b],
         je = neighbours.begin() + begin[b + 1];
    while (i != ie && j != je) {
      if (*i < *j) {
        ++i;
      } else if (*j < *i) {
        ++j;
      } else {
        if (*i != a && *i != b) return true;
        ++i;
        ++j;
      }
    }
    return false;
  }

  // Calls visit(a, b) with the global feature indices of every inlier match.
  template <typename Visit>
  static void ForEachMatch(const std::map<int64_t, uint32_t>& offset,
                           const std::map<int64_t, size_t>& num_features,
                           const std::vector<const VerifiedPair*>& pairs,
                           Visit&& visit) {
    for (const VerifiedPair* pair : pairs) {
      const uint32_t a = offset.at(pair->image_id1);
      const uint32_t b = offset.at(pair->image_id2);
      const size_t na = num_features.at(pair->image_id1);
      const size_t nb = num_features.at(pair->image_id2);
      for (const FeatureMatch& m : pair->inlier_matches) {
        if (m.idx1 < na && m.idx2 < nb) visit(a + m.idx1, b + m.idx2);
      }
    }
  }
};

}  // namespace

Tracks BuildTracks(const std::map<int64_t, size_t>& num_features,
                   const std::vector<VerifiedPair>& pairs) {
  // Features of all images in one index space.
  std::map<int64_t, uint32_t> offset;
  uint32_t total = 0;
  for (const auto& [image_id, n] : num_features) {
    offset[image_id] = total;
    total += static_cast<uint32_t>(n);
  }
  UnionFind sets(total);
  std::vector<uint8_t> matched(total, 0);
  // The images of each set (sorted), kept at the root: a join that would
  // put two features of one image in a track is refused.
  std::unordered_map<uint32_t, std::vector<int64_t>> images_of;
  auto images = [&](uint32_t root, int64_t image_id) -> std::vector<int64_t>& {
    auto [it, inserted] = images_of.try_emplace(root);
    if (inserted) it->second = {image_id};
    return it->second;
  };
  size_t refused = 0;
  auto join = [&](uint32_t fa, uint32_t fb, int64_t image_a, int64_t image_b) {
    const uint32_t ra = sets.Find(fa), rb = sets.Find(fb);
    if (ra == rb) return;
    std::vector<int64_t>& ia = images(ra, image_a);
    std::vector<int64_t>& ib = images(rb, image_b);
    std::vector<int64_t> joined;
    std::set_union(ia.begin(), ia.end(), ib.begin(), ib.end(),
                   std::back_inserter(joined));
    if (joined.size() != ia.size() + ib.size()) {
      ++refused;
      return;
    }
    sets.Union(fa, fb);
    const uint32_t root = sets.Find(fa);
    images_of.erase(root == ra ? rb : ra);
    images_of[root] = std::move(joined);
    matched[fa] = matched[fb] = 1;
  };
  // The matches a triangle confirms first, then the rest; strong pairs
  // first in each pass. A wrong match that came first used to join two
  // points' tracks, and the right matches after it were refused: on a
  // dense 150-image strip with 10 % wrong matches 52k observations were
  // left of the 94k COLMAP's mapper kept.
  const std::vector<const VerifiedPair*> order =
      PairsStrongestFirst(offset, pairs);
  const MatchGraph graph(total, offset, num_features, order);
  for (const bool confirmed : {true, false}) {
    for (const VerifiedPair* pair : order) {
      const int64_t image_a = pair->image_id1, image_b = pair->image_id2;
      MatchGraph::ForEachMatch(offset, num_features, {pair},
                               [&](uint32_t fa, uint32_t fb) {
                                 if (graph.Confirmed(fa, fb) == confirmed) {
                                   join(fa, fb, image_a, image_b);
                                 }
                               });
    }
  }
  // Group by root, in image then feature order.
  std::unordered_map<uint32_t, std::vector<TrackElement>> by_root;
  for (const auto& [image_id, n] : num_features) {
    const uint32_t base = offset[image_id];
    for (uint32_t i = 0; i < n; ++i) {
      if (matched[base + i])
        by_root[sets.Find(base + i)].push_back({image_id, i});
    }
  }
  Tracks tracks;
  tracks.refused_matches = refused;
  for (const auto& [image_id, n] : num_features) {
    tracks.feature_track[image_id].assign(n, -1);
  }
  std::vector<uint32_t> roots;
  roots.reserve(by_root.size());
  for (const auto& [root, elements] : by_root) roots.push_back(root);
  std::sort(roots.begin(), roots.end());
  for (const uint32_t root : roots) {
    const std::vector<TrackElement>& elements = by_root[root];
    if (elements.size() < 2) continue;
    const int32_t index = static_cast<int32_t>(tracks.tracks.size());
    for (const TrackElement& e : elements) {
      tracks.feature_track[e.image_id][e.point2D_idx] = index;
    }
    tracks.tracks.push_back(elements);
  }
  return tracks;
}

size_t MergeColocatedFeatures(
    const std::map<int64_t, const std::vector<Eigen::Vector2d>*>& points2D,
    std::vector<VerifiedPair>* pairs) {
  // Per image, per feature: the first feature at its position.
  std::map<int64_t, std::vector<uint32_t>> first;
  for (const auto& [image_id, positions] : points2D) {
    const std::vector<Eigen::Vector2d>& points = *positions;
    std::map<std::pair<double, double>, uint32_t> at;
    std::vector<uint32_t>& f = first[image_id];
    f.resize(points.size());
    for (uint32_t i = 0; i < points.size(); ++i) {
      f[i] = at.try_emplace({points[i].x(), points[i].y()}, i).first->second;
    }
  }
  size_t dropped = 0;
  for (VerifiedPair& pair : *pairs) {
    const auto f1 = first.find(pair.image_id1), f2 = first.find(pair.image_id2);
    if (f1 == first.end() || f2 == first.end()) continue;
    std::set<std::pair<uint32_t, uint32_t>> seen;
    FeatureMatches kept;
    kept.reserve(pair.inlier_matches.size());
    for (const FeatureMatch& m : pair.inlier_matches) {
      if (m.idx1 >= f1->second.size() || m.idx2 >= f2->second.size()) continue;
      const FeatureMatch r{f1->second[m.idx1], f2->second[m.idx2]};
      if (seen.insert({r.idx1, r.idx2}).second) kept.push_back(r);
    }
    dropped += pair.inlier_matches.size() - kept.size();
    pair.inlier_matches = std::move(kept);
  }
  return dropped;
}

Tracks BuildObservationTracks(
    const std::map<int64_t, const std::vector<Eigen::Vector2d>*>& points2D,
    std::vector<VerifiedPair>* pairs) {
  MergeColocatedFeatures(points2D, pairs);
  std::map<int64_t, size_t> num_features;
  for (const auto& [image_id, points] : points2D) {
    num_features[image_id] = points->size();
  }
  return BuildTracks(num_features, *pairs);
}

}  // namespace obsfm
