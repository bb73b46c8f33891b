#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "obsfm/cluster/traffic.h"
#include "obsfm/io/database.h"
#include "obsfm/matching/matcher.h"
#include "obsfm/matching/pair_matching.h"
#include "obsfm/matching/two_view.h"
#include "obsfm/util/progress.h"

namespace obsfm {

class WorkerLinks;

struct MatchStageOptions {
  MatchingOptions matching;
  PairMatchingOptions pair;   // verification, guidance by the prior poses
  int num_threads = 0;        // pairs matched at once (0 = all cores)
  int batch_size = 32;        // pairs committed in one transaction
  ProgressCallback progress;  // (pairs done, pairs to do) of this run
  // A distributed run's workers (cluster/links.h), which then match and
  // verify every pair (this process writes the database); none: here.
  WorkerLinks* workers = nullptr;
  // Pairs a worker gets in one message (at least its matcher's batch):
  // small enough to spread, large enough for full GPU matcher calls.
  int cluster_batch_pairs = 8;

  void Check() const;  // throws std::invalid_argument
};

// The matching and verification settings the stored pairs depend on, as
// one line of "key value" pairs (the backend and threads give the same).
std::string MatchingSettings(const MatchStageOptions& options);

struct MatchSummary {
  std::string backend;
  size_t pairs_total = 0;
  size_t pairs_matched = 0;  // in this run
  size_t pairs_already_done = 0;
  size_t pairs_verified = 0;  // of this run: calibrated, uncalibrated, planar
  size_t pairs_guided = 0;    // matched within a prior epipolar band
  size_t matches = 0;         // raw matches of this run
  size_t inliers = 0;         // verified matches of this run
  double time_s = 0;
  // Thread-seconds of this run's descriptor matching, geometric
  // verification, feature reading from the database and writing of the
  // results (local threads; a distributed run's workers report none).
  double matching_s = 0, verification_s = 0, reading_s = 0, writing_s = 0;
  // Seconds of matching plus verification of each pair of this run, by
  // Database::PairId (one thread each; for comparisons of pair sets).
  std::map<uint64_t, double> pair_seconds;
  ClusterTraffic cluster;  // of a distributed run
  // Pairs with an image that has no features, never matched nor stored:
  // the images extraction skipped (name, why), whose pairs are left out,
  // and those not extracted yet, whose pairs wait.
  std::vector<std::pair<std::string, std::string>> skipped_images;
  std::vector<std::string> images_not_extracted;
  size_t pairs_left_out = 0, pairs_waiting = 0;
};

// Reads a COLMAP pair list ("name1 name2" a line; '#' comments). Unknown
// images, a pair of an image with itself and malformed lines are
// InputErrors naming the file and line; repeated pairs are kept once.
std::vector<std::pair<int64_t, int64_t>> ReadPairList(const std::string& path,
                                                      const Database& database);

// Stage 4: descriptor matching and geometric verification of the listed
// pairs; raw matches into `matches`, verified geometry and inliers into
// `two_view_geometries`. Resumable: pairs that have a two-view geometry are
// skipped; a crash loses at most one batch. A pair with an image that has
// no features is never stored: an InputError naming the images, once the
// other pairs are stored, when some are not extracted yet (the stage is
// not done), a warning when extraction skipped them.
MatchSummary MatchPairs(const std::string& database_path,
                        const std::string& pairs_path,
                        const MatchStageOptions& options);
// The same for pairs of image ids (the repair's), pairs waiting for
// features in the summary only.
MatchSummary MatchPairList(
    Database& database, const std::vector<std::pair<int64_t, int64_t>>& pairs,
    const MatchStageOptions& options);

}  // namespace obsfm
