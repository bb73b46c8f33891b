#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "obsfm/pipeline/extract_stage.h"
#include "obsfm/pipeline/map_stage.h"
#include "obsfm/pipeline/match_stage.h"
#include "obsfm/pipeline/pairs_stage.h"
#include "obsfm/pipeline/priors_stage.h"

namespace obsfm {

// The whole pipeline as numbered stages over one workspace folder (see
// docs/interfaces.md): 1 priors, 2 pairs, 3 extract, 4 match (with geometric
// verification), 5 map (tracks, SfM, BA, georeferencing, export), 6 report.
// Each stage records its completion in obsfm_run.json; a rerun skips
// finished stages and resumes interrupted ones (extract and match keep
// every image and pair already written), `from` redoes a stage and all
// after it.
const std::vector<std::string>& RunStageNames();

struct RunOptions {
  std::string images;  // image folder (required)
  std::string pos, rig, gcp;
  std::string truth, truth_rig;  // synthetic ground truth (optional)
  std::string out;               // workspace folder (required)
  std::string from;              // redo from this stage (empty: resume)
  PriorsInput priors;            // options only; paths come from above
  PairSelectionOptions pairs;
  ExtractionOptions extraction;
  MatchStageOptions matching;
  MapStageOptions map;
  // Without any GNSS prior every pair is matched, up to this many images.
  int max_images_without_priors = 300;
  int num_threads = 0;
  // Progress display: -1 bars on a terminal, lines otherwise; 0 none.
  int progress = -1;

  // The values (not the paths, which RunPipeline requires); throws
  // std::invalid_argument.
  void Check() const;
};

struct RunSummary {
  std::string out;
  size_t images_in_folder = 0;
  size_t images_used = 0;  // with priors (or all without priors)
  bool priors = true;      // GNSS priors were available
  std::string method;
  size_t pairs_selected = 0;
  ExtractionSummary extraction;  // of this run
  MatchSummary matching;         // of this run
  MapSummary map;                // from summary.json when skipped
  bool map_ran = false;
  std::vector<std::string> skipped_stages;                // already done
  std::vector<std::pair<std::string, double>> timings_s;  // this run
  std::vector<std::string> warnings;
  std::string report_path;
};

RunSummary RunPipeline(const RunOptions& options);

// The brief report printed at the end: images oriented, points, RMSE,
// pairs, ground truth error, time per stage.
std::string RunBriefReport(const RunSummary& summary);

}  // namespace obsfm
