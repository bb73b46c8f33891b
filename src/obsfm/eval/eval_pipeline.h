#pragma once

#include <optional>
#include <string>
#include <vector>

#include "obsfm/pipeline/extract_stage.h"
#include "obsfm/pipeline/map_stage.h"
#include "obsfm/pipeline/match_stage.h"
#include "obsfm/pipeline/pairs_stage.h"
#include "obsfm/synthetic/synthetic_block.h"

namespace obsfm {

// The paper's Section 5.5 on a rendered block with ground truth: for each
// pair-selection method, the pairs matched, the matching time, the images
// oriented, the points, the BA RMSE, and (beyond the paper) the pose error
// against the truth; optionally the parameter sweeps of Sections 5.2-5.3
// (R_o, R_w: images connected and RMSE). Features are extracted once and
// the union of all selected pairs is matched once; a method's matching time
// is the sum of its pairs' times (one thread each), so every method is timed
// on the same matches.
struct EvalOptions {
  std::string out;  // block/, database.db, runs/<label>/, eval.json, eval.html
  SyntheticBlockOptions block;
  std::vector<PairMethod> methods = {
      PairMethod::kFullTcn, PairMethod::kReducedTcn, PairMethod::kMst,
      PairMethod::kMstExpansion, PairMethod::kKnn};
  PairSelectionOptions pairs;        // the paper's parameters
  bool sweep_overlap_ratio = false;  // R_o in ro_values (MST-Expansion)
  bool sweep_weight_ratio = false;   // R_w in rw_values (MST-Expansion)
  std::vector<double> ro_values = {0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8};
  std::vector<double> rw_values = {0.0, 0.1, 0.2, 0.3, 0.4, 0.5,
                                   0.6, 0.7, 0.8, 0.9, 1.0};
  ExtractionOptions extraction;
  MatchStageOptions matching;
  MapStageOptions map;
  int num_threads = 0;
  int progress = -1;  // as RunOptions::progress

  void Check() const;
};

struct EvalRow {
  std::string label;   // "mst-expansion", "R_o=0.3", ...
  std::string method;  // pair-selection method
  std::optional<double> parameter;
  size_t images = 0;
  size_t pairs = 0;
  size_t pairs_verified = 0;
  double match_s = 0;  // sum over the pairs
  size_t oriented = 0, models = 0, points = 0;
  double reprojection_rmse_px = 0;
  std::optional<PoseComparison> ground_truth;
  double map_s = 0;
};

struct EvalSummary {
  size_t images = 0;
  uint64_t intersection_tests = 0;
  size_t union_pairs = 0;
  double extract_s = 0, match_union_s = 0;
  std::vector<EvalRow> methods, sweep_ro, sweep_rw;
  std::string json_path, html_path;
};

EvalSummary RunEvaluation(const EvalOptions& options);

// A table like the paper's Tables 2 and 3 and Figure 16, one row each.
std::string EvalTable(const std::vector<EvalRow>& rows);
std::string EvalToJson(const EvalSummary& summary);

}  // namespace obsfm
