#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "obsfm/io/database.h"
#include "obsfm/pipeline/match_stage.h"
#include "obsfm/pipeline/pairs_stage.h"

namespace obsfm {

// Beyond the paper: MST-Expansion leaves about two pairs per image, and on
// real blocks that gives images whose tracks are too short to register.
// After matching, the repair finds those weak images in the verified pairs
// and matches a few more of their Reduced-TCN candidates, strongest first,
// within a budget of pairs per image over the whole block.
struct RepairOptions {
  bool enabled = true;  // `--no-repair`: off
  // An image is weak with fewer verified pairs than this, ...
  int min_verified_pairs = 2;
  // ... with fewer features in tracks of three or more images (what
  // registration can find in the model: two-view tracks are not
  // triangulated after the initial pair; 4x the mapper's 30 inliers), ...
  int min_multiview_features = 120;
  // ... or with a selected pair that failed verification.
  bool weak_on_failed_pair = true;
  // Candidate pairs matched per weak image in one round.
  int pairs_per_weak_image = 2;
  // All matched pairs (selected and repaired) per image at most.
  double max_pairs_per_image = 2.5;
  int max_rounds = 2;          // weakness is re-measured after each round
  MatchStageOptions matching;  // how the added pairs are matched

  void Check() const;  // throws std::invalid_argument
};

// A pair the repair may match: two image names and the Reduced-TCN weight.
struct RepairCandidate {
  std::string name1, name2;
  double weight = 0;
};

// An image found weak and why.
struct WeakImage {
  std::string name;
  size_t verified_pairs = 0;
  size_t failed_pairs = 0;
  size_t multiview_features = 0;
  std::string reason;
};

struct RepairedPair {
  std::string name1, name2;
  double weight = 0;
  std::string image;  // the weak image it was matched for ("": earlier run)
  bool verified = false;
  size_t inliers = 0;
};

struct RepairSummary {
  bool ran = false;
  size_t pairs_before = 0;  // matched pairs in the database before
  size_t budget = 0;        // pairs the repair could add
  size_t candidates = 0;    // Reduced-TCN pairs not matched before
  int rounds = 0;
  std::vector<WeakImage> weak_images;  // as first found
  size_t still_weak = 0;               // after the last round
  // The pairs the repair chose, in order. It decides from the selection's
  // pairs alone, so a rerun (after a kill, or with --from) chooses the same;
  // those an earlier run matched are read back, not matched again.
  std::vector<RepairedPair> pairs;
  size_t pairs_added = 0;
  size_t pairs_reused = 0;  // of them, found matched in the database
  // With a selection: its pair ids and the repair's, what the mapper uses
  // (other pairs in the database are not); empty: every pair.
  std::set<uint64_t> pair_ids;
  // After mapping: images left out of the largest model that the repair
  // matched more pairs for, and whether the block was mapped again.
  size_t unoriented = 0;
  bool remapped = false;
  double time_s = 0;
};

// The weak images of a database's verified pairs, weakest first (no
// verified pair, then fewest multi-view features).
std::vector<WeakImage> FindWeakImages(const Database& database,
                                      const RepairOptions& options);

// The Reduced-TCN of the priors (SelectPairs with `options`), strongest
// first: the pairs the repair chooses from.
std::vector<RepairCandidate> RepairCandidates(
    const PriorBlock& block, const PairSelectionOptions& options);

// Matches candidates for the weak images into the database (resumable as
// the match stage). `selected`: the pair ids of the pair selection, which
// the repair starts from (other matched pairs in the database only save
// matching them again); empty: every pair in the database counts as
// selected.
RepairSummary RepairWeakImages(const std::string& database_path,
                               const std::vector<RepairCandidate>& candidates,
                               const std::set<uint64_t>& selected,
                               const RepairOptions& options);

// After a mapping that left images out of the largest model: up to
// pairs_per_weak_image candidates joining each of them to images in the
// model (`oriented`), strongest first, within the budget; the pairs are
// added to `summary`. Returns how many of them verified (none: mapping
// again would change nothing).
size_t RepairUnorientedImages(const std::string& database_path,
                              const std::vector<RepairCandidate>& candidates,
                              const std::set<std::string>& oriented,
                              const RepairOptions& options,
                              RepairSummary* summary);

}  // namespace obsfm
