#include "obsfm/sfm/tracks.h"

#include <algorithm>
#include <iterator>
#include <set>
#include <unordered_map>

#include "obsfm/util/union_find.h"

namespace obsfm {

Tracks BuildTracks(const std::map<int64_t, size_t>& num_features,
                   const std::vector<VerifiedPair>& pairs) {
  // Features of all images in one index space.
  std::map<int64_t, uint32_t> offset;
  std::vector<int64_t> image_of;
  uint32_t total = 0;
  for (const auto& [image_id, n] : num_features) {
    offset[image_id] = total;
    total += static_cast<uint32_t>(n);
  }
  UnionFind sets(total);
  std::vector<uint8_t> matched(total, 0);
  // The images of each set (sorted), kept at the root: a join that would
  // put two features of one image in a track is refused. Strong pairs go
  // first, so a stray match cannot take over their tracks.
  std::unordered_map<uint32_t, std::vector<int64_t>> images_of;
  auto images = [&](uint32_t root, int64_t image_id) -> std::vector<int64_t>& {
    auto [it, inserted] = images_of.try_emplace(root);
    if (inserted) it->second = {image_id};
    return it->second;
  };
  std::vector<const VerifiedPair*> order;
  for (const VerifiedPair& pair : pairs) {
    if (IsUsableTwoViewConfig(pair.config)) order.push_back(&pair);
  }
  std::stable_sort(order.begin(), order.end(),
                   [](const auto* a, const auto* b) {
                     return a->inlier_matches.size() > b->inlier_matches.size();
                   });
  size_t refused = 0;
  for (const VerifiedPair* pair : order) {
    auto a = offset.find(pair->image_id1), b = offset.find(pair->image_id2);
    if (a == offset.end() || b == offset.end()) continue;
    const size_t na = num_features.at(pair->image_id1);
    const size_t nb = num_features.at(pair->image_id2);
    for (const FeatureMatch& m : pair->inlier_matches) {
      if (m.idx1 >= na || m.idx2 >= nb) continue;
      const uint32_t fa = a->second + m.idx1, fb = b->second + m.idx2;
      const uint32_t ra = sets.Find(fa), rb = sets.Find(fb);
      if (ra == rb) continue;
      std::vector<int64_t>& ia = images(ra, pair->image_id1);
      std::vector<int64_t>& ib = images(rb, pair->image_id2);
      std::vector<int64_t> joined;
      std::set_union(ia.begin(), ia.end(), ib.begin(), ib.end(),
                     std::back_inserter(joined));
      if (joined.size() != ia.size() + ib.size()) {
        ++refused;
        continue;
      }
      sets.Union(fa, fb);
      const uint32_t root = sets.Find(fa);
      images_of.erase(root == ra ? rb : ra);
      images_of[root] = std::move(joined);
      matched[fa] = matched[fb] = 1;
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
