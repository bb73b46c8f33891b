#include "obsfm/pipeline/match_stage.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>

#include "obsfm/cluster/coordinator.h"
#include "obsfm/matching/pair_matching.h"
#include "obsfm/pipeline/mapper_input.h"
#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"
#include "obsfm/util/threading.h"
#include "obsfm/util/timer.h"
#include "obsfm/util/work_queue.h"

namespace obsfm {
namespace {

// The prior pose of a database image row (none without both prior_q and
// prior_t).
std::optional<CameraPose> PriorPoseOf(const DbImage& i) {
  if (i.prior_q.hasNaN() || i.prior_t.hasNaN()) return std::nullopt;
  CameraPose pose;
  pose.cam_from_world =
      Eigen::Quaterniond(i.prior_q[0], i.prior_q[1], i.prior_q[2], i.prior_q[3])
          .normalized()
          .toRotationMatrix();
  pose.center = i.prior_t;
  return pose;
}

// Features of recently used images: pair lists sorted by their first image
// reuse it many times in a row.
class FeatureCache {
 public:
  FeatureCache(const Database& db, std::mutex& db_mutex, size_t capacity)
      : db_(db), db_mutex_(db_mutex), capacity_(capacity) {
    for (const DbCamera& c : db.ReadCameras()) cameras_[c.camera_id] = c;
    // Positions in metres, whatever the schema keeps them in.
    for (const DbImage& i : ReadPriorPositions(db, nullptr, std::nullopt,
                                               /*warn=*/false)) {
      camera_of_[i.image_id] = i.camera_id;
      if (const auto prior = PriorPoseOf(i)) priors_[i.image_id] = *prior;
    }
  }

  std::shared_ptr<const ImageFeatures> Get(int64_t image_id) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (auto it = entries_.find(image_id); it != entries_.end())
        return it->second;
    }
    FeatureKeypoints keypoints;
    FeatureDescriptors descriptors;
    {
      std::lock_guard<std::mutex> lock(db_mutex_);
      keypoints = db_.ReadKeypoints(image_id);
      descriptors = db_.ReadDescriptors(image_id);
    }
    const DbCamera& camera = cameras_.at(camera_of_.at(image_id));
    const auto prior = priors_.find(image_id);
    auto features = MakeImageFeatures(
        std::move(keypoints), std::move(descriptors),
        IntrinsicsOf(camera, db_.path()), camera.prior_focal_length,
        prior != priors_.end() ? std::optional<CameraPose>(prior->second)
                               : std::nullopt);
    std::lock_guard<std::mutex> lock(mutex_);
    entries_[image_id] = features;
    order_.push_back(image_id);
    while (order_.size() > capacity_) {
      entries_.erase(order_.front());
      order_.pop_front();
    }
    return features;
  }

 private:
  const Database& db_;
  std::mutex& db_mutex_;
  size_t capacity_;
  std::map<int64_t, DbCamera> cameras_;
  std::map<int64_t, int64_t> camera_of_;
  std::map<int64_t, CameraPose> priors_;
  std::mutex mutex_;
  std::map<int64_t, std::shared_ptr<const ImageFeatures>> entries_;
  std::deque<int64_t> order_;
};

// The images of a pair list without features (keypoints and descriptors):
// their pairs are not matched, so that no stored pair claims work that was
// not done.
class FeaturelessImages {
 public:
  explicit FeaturelessImages(const Database& db)
      : db_(db), skipped_(db.ReadSkippedImages()) {
    for (const DbImage& image : db.ReadImages()) {
      names_[image.image_id] = image.name;
    }
  }
  // True, and counted in the summary, when an image of `pair` has none.
  bool LeavesOut(const std::pair<int64_t, int64_t>& pair,
                 MatchSummary* summary) {
    const bool a = Lacks(pair.first), b = Lacks(pair.second);
    if (!a && !b) return false;
    const bool waits = (a && !skipped_.count(names_[pair.first])) ||
                       (b && !skipped_.count(names_[pair.second]));
    ++(waits ? summary->pairs_waiting : summary->pairs_left_out);
    return true;
  }
  void Report(MatchSummary* summary) const {
    for (const auto& [id, lacks] : lacks_) {
      if (!lacks) continue;
      const std::string& name = names_.at(id);
      if (const auto it = skipped_.find(name); it != skipped_.end()) {
        summary->skipped_images.emplace_back(name, it->second);
      } else {
        summary->images_not_extracted.push_back(name);
      }
    }
  }

 private:
  bool Lacks(int64_t id) {
    const auto it = lacks_.find(id);
    if (it != lacks_.end()) return it->second;
    return lacks_[id] = !db_.HasKeypoints(id) || !db_.HasDescriptors(id);
  }
  const Database& db_;
  std::map<std::string, std::string> skipped_;
  std::map<int64_t, std::string> names_;
  std::map<int64_t, bool> lacks_;
};

}  // namespace

std::string MatchingSettings(const MatchStageOptions& m) {
  const MatchingOptions& a = m.matching;
  const VerificationOptions& v = m.pair.verification;
  return fmt::format(
      "ratio {} distance {} cross_check {} max_matches {} flann {} {} {} "
      "guided {} {} error {} confidence {} trials {} min_inliers {} "
      "min_ratio {} h_ratio {} e_f_ratio {} watermark {} {} {} {}",
      a.max_ratio, a.max_distance, a.cross_check, a.max_num_matches,
      a.flann_min_features, a.flann_trees, a.flann_checks,
      m.pair.guided_by_priors, m.pair.guided_max_angle_deg, v.max_error,
      v.confidence, v.max_num_trials, v.min_num_inliers, v.min_inlier_ratio,
      v.max_h_inlier_ratio, v.min_e_f_inlier_ratio, v.detect_watermark,
      v.watermark_border_size, v.watermark_min_inlier_ratio,
      v.watermark_max_shift);
}

void MatchStageOptions::Check() const {
  matching.Check();
  pair.Check();
  if (batch_size < 1 || cluster_batch_pairs < 1) {
    throw std::invalid_argument("batch_size and cluster_batch_pairs >= 1");
  }
}

std::vector<std::pair<int64_t, int64_t>> ReadPairList(
    const std::string& path, const Database& database) {
  const TextFile file = TextFile::Read(path);
  std::map<std::string, int64_t> ids;
  for (const DbImage& image : database.ReadImages())
    ids[image.name] = image.image_id;
  std::vector<std::pair<int64_t, int64_t>> pairs;
  std::set<uint64_t> seen;
  for (size_t i = 0; i < file.lines.size(); ++i) {
    const int line = static_cast<int>(i + 1);
    const std::string_view text = Trim(file.lines[i]);
    if (text.empty() || text.front() == '#') continue;
    const size_t space = text.find_first_of(" \t");
    if (space == std::string_view::npos) {
      throw InputError(path, line, "expected two image names");
    }
    const std::string a(text.substr(0, space));
    const std::string b(Trim(text.substr(space)));
    if (b.empty() || b.find_first_of(" \t") != std::string::npos) {
      throw InputError(path, line, "expected two image names");
    }
    for (const std::string* name : {&a, &b}) {
      if (!ids.count(*name)) {
        throw InputError(
            path, line,
            fmt::format("image \"{}\" is not in the database", *name));
      }
    }
    if (a == b) {
      throw InputError(path, line,
                       fmt::format("pair of \"{}\" with itself", a));
    }
    if (seen.insert(Database::PairId(ids[a], ids[b])).second) {
      pairs.emplace_back(ids[a], ids[b]);
    }
  }
  return pairs;
}

MatchSummary MatchPairs(const std::string& database_path,
                        const std::string& pairs_path,
                        const MatchStageOptions& options) {
  Database db = Database::OpenExisting(database_path);
  const MatchSummary summary =
      MatchPairList(db, ReadPairList(pairs_path, db), options);
  if (!summary.images_not_extracted.empty()) {
    throw InputError(
        database_path, 0,
        fmt::format("{} pairs wait for the features of {} images not "
                    "extracted yet ({}): extract them, then match again (the "
                    "{} pairs matched now are kept)",
                    summary.pairs_waiting, summary.images_not_extracted.size(),
                    EchoText(Join(summary.images_not_extracted, ", "), 400),
                    summary.pairs_matched));
  }
  return summary;
}

MatchSummary MatchPairList(
    Database& db, const std::vector<std::pair<int64_t, int64_t>>& pairs,
    const MatchStageOptions& options) {
  Timer timer;
  options.Check();
  // A distributed run's matchers are the workers'.
  const auto matcher =
      options.workers ? nullptr : FeatureMatcher::Create(options.matching);
  MatchSummary summary;
  if (matcher) summary.backend = BackendName(matcher->backend());
  summary.pairs_total = pairs.size();

  std::vector<std::pair<int64_t, int64_t>> todo;
  FeaturelessImages featureless(db);
  for (const auto& p : pairs) {
    if (db.HasTwoViewGeometry(p.first, p.second)) {
      ++summary.pairs_already_done;
    } else if (featureless.LeavesOut(p, &summary)) {
      continue;
    } else {
      todo.push_back(p);
    }
  }
  featureless.Report(&summary);
  if (summary.pairs_left_out > 0) {
    spdlog::info(
        "match: {} pairs left out: {} images were skipped at "
        "extraction",
        summary.pairs_left_out, summary.skipped_images.size());
  }
  if (summary.pairs_already_done > 0) {
    spdlog::info("match: {} of {} pairs already verified",
                 summary.pairs_already_done, pairs.size());
  }

  // A GPU matcher takes batches of pairs (one submission each); each
  // worker verifies its batch on the CPU while another's is on the device.
  const size_t batch = matcher ? std::max(1, matcher->batch_size()) : 1;
  const size_t batches = (todo.size() + batch - 1) / batch;
  const int threads = std::min<int>(ResolveNumThreads(options.num_threads),
                                    std::max<size_t>(1, batches));
  WorkQueue queue(threads);
  // The cache reads the database under the queue's commit lock.
  FeatureCache cache(db, queue.commit_mutex(), 8 + 4 * threads + 2 * batch);
  std::vector<PairResult> pending;
  auto flush = [&] {  // under the commit lock
    if (pending.empty()) return;
    Timer write_timer;
    DatabaseTransaction transaction(db);
    for (const PairResult& r : pending) {
      db.WriteMatches(r.id1, r.id2, r.matches);
      db.WriteTwoViewGeometry(r.id1, r.id2, r.geometry);
    }
    transaction.Commit();
    pending.clear();
    summary.writing_s += write_timer.ElapsedSeconds();
  };
  size_t done = 0;
  auto commit = [&](MatchedPair& m) {  // under the commit lock
    PairResult& r = m.result;
    summary.pair_seconds[Database::PairId(r.id1, r.id2)] = m.seconds;
    summary.matching_s += m.match_seconds;
    summary.verification_s += m.verify_seconds;
    summary.reading_s += m.read_seconds;
    summary.matches += r.matches.size();
    summary.inliers += r.geometry.inlier_matches.size();
    summary.pairs_verified += IsUsableTwoViewConfig(r.geometry.config);
    summary.pairs_guided += m.guided;
    ++summary.pairs_matched;
    spdlog::debug("match: pair {}-{}: {} matches, {} inliers, config {}", r.id1,
                  r.id2, r.matches.size(), r.geometry.inlier_matches.size(),
                  TwoViewConfigName(r.geometry.config));
    pending.push_back(std::move(r));
    if (pending.size() >= static_cast<size_t>(options.batch_size)) flush();
    if (++done % 50 == 0 || done == todo.size()) {
      spdlog::info("match: [{}/{}] pairs", done, todo.size());
    }
    if (options.progress) options.progress(done, todo.size());
  };
  const FeatureSource features = [&](int64_t id) { return cache.Get(id); };
  try {
    if (options.workers) {
      // The features are read here (one thread: no lock taken).
      summary.cluster = MatchOnWorkers(*options.workers, todo, features,
                                       options.cluster_batch_pairs, commit);
      spdlog::info("match: {}", DescribeTraffic(summary.cluster,
                                                summary.pairs_matched, "pair"));
      if (!options.workers->hello.empty()) {
        summary.backend =
            DecodeHello(options.workers->hello[0]).matcher_backend;
      }
    } else {
      queue.Run<std::vector<MatchedPair>>(
          batches,
          [&](size_t k) {
            const size_t begin = k * batch;
            const size_t end = std::min(todo.size(), begin + batch);
            return MatchAndVerify(*matcher, features, options.pair,
                                  {todo.begin() + begin, todo.begin() + end});
          },
          [&](size_t, std::vector<MatchedPair>& results) {
            for (MatchedPair& m : results) commit(m);
          });
    }
  } catch (...) {
    std::lock_guard<std::mutex> lock(queue.commit_mutex());
    flush();  // what was verified stays, also when a worker failed
    throw;
  }
  flush();
  summary.time_s = timer.ElapsedSeconds();
  if (summary.pairs_matched > 0 && !options.workers) {
    spdlog::info(
        "match: {} pairs in {:.2f} s; per pair {:.4f} s matching, {:.4f} s "
        "verification, {:.4f} s reading features, {:.4f} s writing",
        summary.pairs_matched, summary.time_s,
        summary.matching_s / summary.pairs_matched,
        summary.verification_s / summary.pairs_matched,
        summary.reading_s / summary.pairs_matched,
        summary.writing_s / summary.pairs_matched);
  }
  return summary;
}

}  // namespace obsfm
