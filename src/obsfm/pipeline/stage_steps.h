#pragma once

#include <functional>
#include <string>

#include "obsfm/pipeline/extract_stage.h"
#include "obsfm/pipeline/map_stage.h"
#include "obsfm/pipeline/match_stage.h"

namespace obsfm {

// How `run` and `eval` show a stage's progress on stderr.
struct ProgressDisplay {
  bool show = false;     // a bar (or plain lines) per counting stage
  int interactive = -1;  // -1: bars on a terminal, lines otherwise; 1: bars

  // From the `--progress` value: -1 auto, 0 none, 1 bars.
  static ProgressDisplay FromFlag(int progress) {
    return {progress != 0, progress < 0 ? -1 : progress};
  }
};

// The extract, match and map stages as `run` and `eval` both run them: the
// stage's options with `num_threads`, a progress bar, and the bar's closing
// note from `finish` (nothing when empty).
ExtractionSummary ExtractStep(
    const PriorsInput& input, const std::string& database,
    ExtractionOptions options, int num_threads, const ProgressDisplay& display,
    const std::function<std::string(const ExtractionSummary&)>& finish = {});
MatchSummary MatchStep(
    const std::string& database, const std::string& pairs,
    MatchStageOptions options, int num_threads, const ProgressDisplay& display,
    const std::function<std::string(const MatchSummary&)>& finish = {});
MapSummary MapStep(
    const MapInput& input, MapStageOptions options, int num_threads,
    const ProgressDisplay& display,
    const std::function<std::string(const MapSummary&)>& finish = {});

}  // namespace obsfm
