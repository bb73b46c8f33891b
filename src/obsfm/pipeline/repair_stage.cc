#include "obsfm/pipeline/repair_stage.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <stdexcept>

#include "obsfm/sfm/tracks.h"
#include "obsfm/util/timer.h"

namespace obsfm {
namespace {

// Per image id: how its verified pairs and tracks stand.
struct ImageStrength {
  size_t verified_pairs = 0, failed_pairs = 0, multiview_features = 0;
};

// Keypoint positions per image id (the tracks merge colocated features).
using Positions = std::map<int64_t, std::vector<Eigen::Vector2d>>;

Positions ReadPositions(const Database& db,
                        const std::vector<DbImage>& images) {
  Positions positions;
  for (const DbImage& image : images) {
    std::vector<Eigen::Vector2d>& p = positions[image.image_id];
    for (const FeatureKeypoint& k : db.ReadKeypoints(image.image_id)) {
      p.emplace_back(k.x, k.y);
    }
  }
  return positions;
}

std::map<int64_t, ImageStrength> StrengthOf(
    const std::vector<DbImage>& images, const std::vector<VerifiedPair>& pairs,
    const Positions& positions) {
  std::map<int64_t, ImageStrength> strength;
  for (const DbImage& image : images) strength[image.image_id];
  std::vector<VerifiedPair> usable;
  for (const VerifiedPair& p : pairs) {
    const bool ok = IsUsableTwoViewConfig(p.config);
    for (const int64_t id : {p.image_id1, p.image_id2}) {
      ImageStrength& s = strength[id];
      (ok ? s.verified_pairs : s.failed_pairs) += 1;
    }
    if (ok) usable.push_back(p);
  }
  // The mapper's tracks (pipeline/mapper_input.cc).
  std::map<int64_t, const std::vector<Eigen::Vector2d>*> points2D;
  for (const auto& [id, p] : positions) points2D[id] = &p;
  const Tracks tracks = BuildObservationTracks(points2D, &usable);
  for (const auto& track : tracks.tracks) {
    if (track.size() < 3) continue;
    for (const TrackElement& e : track) {
      ++strength[e.image_id].multiview_features;
    }
  }
  return strength;
}

std::vector<WeakImage> WeakImagesOf(const std::vector<DbImage>& images,
                                    const std::vector<VerifiedPair>& pairs,
                                    const Positions& positions,
                                    const RepairOptions& options) {
  const std::map<int64_t, ImageStrength> strength =
      StrengthOf(images, pairs, positions);
  std::vector<WeakImage> weak;
  for (const DbImage& image : images) {
    const ImageStrength& s = strength.at(image.image_id);
    std::vector<std::string> why;
    if (s.verified_pairs < static_cast<size_t>(options.min_verified_pairs)) {
      why.push_back(fmt::format("{} verified pair{} (< {})", s.verified_pairs,
                                s.verified_pairs == 1 ? "" : "s",
                                options.min_verified_pairs));
    }
    if (s.multiview_features <
        static_cast<size_t>(options.min_multiview_features)) {
      why.push_back(fmt::format("{} features in tracks of 3+ images (< {})",
                                s.multiview_features,
                                options.min_multiview_features));
    }
    if (options.weak_on_failed_pair && s.failed_pairs > 0) {
      why.push_back(fmt::format("{} pair{} failed verification", s.failed_pairs,
                                s.failed_pairs == 1 ? "" : "s"));
    }
    if (why.empty()) continue;
    std::string reason;
    for (const std::string& w : why) reason += (reason.empty() ? "" : ", ") + w;
    weak.push_back({image.name, s.verified_pairs, s.failed_pairs,
                    s.multiview_features, reason});
  }
  std::stable_sort(weak.begin(), weak.end(),
                   [](const WeakImage& a, const WeakImage& b) {
                     const bool a0 = a.verified_pairs == 0;
                     const bool b0 = b.verified_pairs == 0;
                     if (a0 != b0) return a0;
                     return a.multiview_features < b.multiview_features;
                   });
  return weak;
}

// The candidates by image id, strongest first, and their weights by pair.
struct CandidateIndex {
  std::map<int64_t, std::vector<std::pair<int64_t, double>>> by_image;
  std::map<uint64_t, double> weight;
};

CandidateIndex IndexCandidates(const std::vector<RepairCandidate>& candidates,
                               const std::map<std::string, int64_t>& ids) {
  CandidateIndex index;
  for (const RepairCandidate& c : candidates) {
    const auto a = ids.find(c.name1), b = ids.find(c.name2);
    if (a == ids.end() || b == ids.end() || a->second == b->second) continue;
    if (!index.weight.emplace(Database::PairId(a->second, b->second), c.weight)
             .second) {
      continue;
    }
    index.by_image[a->second].push_back({b->second, c.weight});
    index.by_image[b->second].push_back({a->second, c.weight});
  }
  for (auto& [id, list] : index.by_image) {
    std::stable_sort(
        list.begin(), list.end(),
        [](const auto& x, const auto& y) { return x.second > y.second; });
  }
  return index;
}

// The database, its images and candidates, and the pairs matched so far:
// rounds of candidate pairs for weak images, matched and recorded.
class Repairer {
 public:
  // `use`: the pairs the repair starts from (empty: every pair in the
  // database); the database's other pairs are only a cache of matching.
  Repairer(const std::string& database_path,
           const std::vector<RepairCandidate>& candidates,
           const std::set<uint64_t>& use, const RepairOptions& options)
      : db_(Database::Open(database_path)),
        images_(db_.ReadImages()),
        positions_(ReadPositions(db_, images_)),
        options_(options),
        restricted_(!use.empty()) {
    for (const DbImage& image : images_) {
      ids_[image.name] = image.image_id;
      names_[image.image_id] = image.name;
    }
    index_ = IndexCandidates(candidates, ids_);
    for (const VerifiedPair& p : db_.ReadVerifiedPairs()) {
      const uint64_t id = Database::PairId(p.image_id1, p.image_id2);
      if (!restricted_ || use.count(id)) matched_.insert(id);
    }
    ReadPairs();
  }

  std::vector<std::string> ImageNames() const {
    std::vector<std::string> names;
    for (const DbImage& image : images_) names.push_back(image.name);
    return names;
  }
  size_t NumMatched() const { return matched_.size(); }
  size_t Budget() const {
    const auto limit = static_cast<size_t>(
        std::floor(options_.max_pairs_per_image * images_.size()));
    return limit > matched_.size() ? limit - matched_.size() : 0;
  }
  size_t UnmatchedCandidates() const {
    size_t n = 0;
    for (const auto& [pair, weight] : index_.weight) n += !matched_.count(pair);
    return n;
  }
  std::vector<WeakImage> Weak() const {
    return WeakImagesOf(images_, pairs_, positions_, options_);
  }

  // Up to pairs_per_weak_image unmatched candidates of each weak image
  // (weakest first, strongest candidate first) whose other image passes
  // `partner_ok`, matched; appended to `added`.
  void Round(const std::vector<WeakImage>& weak,
             const std::function<bool(const std::string&)>& partner_ok,
             RepairSummary* summary) {
    const size_t budget = Budget();
    std::vector<std::pair<int64_t, int64_t>> chosen;
    std::vector<std::string> chosen_for;
    for (const WeakImage& w : weak) {
      const int64_t id = ids_.at(w.name);
      const auto list = index_.by_image.find(id);
      if (list == index_.by_image.end()) continue;
      int taken = 0;
      for (const auto& [other, weight] : list->second) {
        if (chosen.size() >= budget || taken >= options_.pairs_per_weak_image) {
          break;
        }
        if (partner_ok && !partner_ok(names_.at(other))) continue;
        const uint64_t pair_id = Database::PairId(id, other);
        if (!matched_.insert(pair_id).second) continue;
        if (restricted_) summary->pair_ids.insert(pair_id);
        chosen.push_back({std::min(id, other), std::max(id, other)});
        chosen_for.push_back(w.name);
        ++taken;
      }
    }
    if (chosen.empty()) return;
    spdlog::info("repair: {} weak images, {} pairs", weak.size(),
                 chosen.size());
    for (const auto& [a, b] : chosen) {
      summary->pairs_reused += db_.HasTwoViewGeometry(a, b);
    }
    MatchPairList(db_, chosen, options_.matching);  // skips those
    for (size_t k = 0; k < chosen.size(); ++k) {
      summary->pairs.push_back(
          Describe(chosen[k].first, chosen[k].second, chosen_for[k]));
    }
    ReadPairs();
  }

 private:
  void ReadPairs() {
    pairs_.clear();
    for (VerifiedPair& p : db_.ReadVerifiedPairs()) {
      if (matched_.count(Database::PairId(p.image_id1, p.image_id2))) {
        pairs_.push_back(std::move(p));
      }
    }
  }

  RepairedPair Describe(int64_t id1, int64_t id2,
                        const std::string& image) const {
    const TwoViewGeometry g = db_.ReadTwoViewGeometry(id1, id2);
    const auto w = index_.weight.find(Database::PairId(id1, id2));
    return {names_.at(id1),
            names_.at(id2),
            w == index_.weight.end() ? 0.0 : w->second,
            image,
            IsUsableTwoViewConfig(g.config),
            g.inlier_matches.size()};
  }

  Database db_;
  std::vector<DbImage> images_;
  Positions positions_;
  RepairOptions options_;
  std::map<std::string, int64_t> ids_;
  std::map<int64_t, std::string> names_;
  CandidateIndex index_;
  std::vector<VerifiedPair> pairs_;
  std::set<uint64_t> matched_;  // and chosen
  bool restricted_;             // to `use` and what the rounds chose
};

}  // namespace

void RepairOptions::Check() const {
  if (min_verified_pairs < 0 || min_multiview_features < 0) {
    throw std::invalid_argument(
        "repair: min_verified_pairs and min_multiview_features must be >= 0");
  }
  if (pairs_per_weak_image < 1) {
    throw std::invalid_argument("repair: pairs_per_weak_image must be >= 1");
  }
  if (!(max_pairs_per_image >= 0) || !std::isfinite(max_pairs_per_image)) {
    throw std::invalid_argument("repair: max_pairs_per_image must be >= 0");
  }
  if (max_rounds < 1) throw std::invalid_argument("repair: max_rounds >= 1");
  matching.Check();
}

std::vector<WeakImage> FindWeakImages(const Database& database,
                                      const RepairOptions& options) {
  const std::vector<DbImage> images = database.ReadImages();
  return WeakImagesOf(images, database.ReadVerifiedPairs(),
                      ReadPositions(database, images), options);
}

std::vector<RepairCandidate> RepairCandidates(
    const PriorBlock& block, const PairSelectionOptions& options) {
  const PairSelection selection = SelectPairs(block, options);
  std::vector<GraphEdge> edges = selection.reduced_tcn;
  std::stable_sort(edges.begin(), edges.end(),
                   [](const GraphEdge& a, const GraphEdge& b) {
                     return a.weight > b.weight;
                   });
  std::vector<RepairCandidate> candidates;
  for (const GraphEdge& e : edges) {
    candidates.push_back(
        {block.images[e.i].name, block.images[e.j].name, e.weight});
  }
  return candidates;
}

RepairSummary RepairWeakImages(const std::string& database_path,
                               const std::vector<RepairCandidate>& candidates,
                               const std::set<uint64_t>& selected,
                               const RepairOptions& options) {
  options.Check();
  Timer timer;
  Repairer repairer(database_path, candidates, selected, options);
  RepairSummary summary;
  summary.ran = true;
  summary.pair_ids = selected;
  summary.pairs_before = repairer.NumMatched();
  summary.candidates = repairer.UnmatchedCandidates();
  summary.budget = repairer.Budget();
  std::vector<WeakImage> weak = repairer.Weak();
  summary.weak_images = weak;
  for (int round = 0; round < options.max_rounds && !weak.empty(); ++round) {
    const size_t before = summary.pairs.size();
    repairer.Round(weak, nullptr, &summary);
    if (summary.pairs.size() == before) break;
    summary.pairs_added += summary.pairs.size() - before;
    ++summary.rounds;
    weak = repairer.Weak();
  }
  summary.still_weak = weak.size();
  summary.time_s = timer.ElapsedSeconds();
  return summary;
}

size_t RepairUnorientedImages(const std::string& database_path,
                              const std::vector<RepairCandidate>& candidates,
                              const std::set<std::string>& oriented,
                              const RepairOptions& options,
                              RepairSummary* summary) {
  options.Check();
  Timer timer;
  Repairer repairer(database_path, candidates, summary->pair_ids, options);
  std::vector<WeakImage> unoriented;
  for (const std::string& name : repairer.ImageNames()) {
    if (!oriented.count(name)) {
      unoriented.push_back({name, 0, 0, 0, "not oriented"});
    }
  }
  const size_t before = summary->pairs.size();
  repairer.Round(
      unoriented,
      [&](const std::string& partner) { return oriented.count(partner) > 0; },
      summary);
  size_t verified = 0;
  for (size_t k = before; k < summary->pairs.size(); ++k) {
    verified += summary->pairs[k].verified;
  }
  summary->pairs_added += summary->pairs.size() - before;
  summary->unoriented = unoriented.size();
  summary->time_s += timer.ElapsedSeconds();
  return verified;
}

}  // namespace obsfm
