#include "obsfm/pipeline/stage_steps.h"

#include "obsfm/util/progress.h"

namespace obsfm {
namespace {

// Runs `step` with a bar of `label` counting `unit`, closed with `finish`.
template <typename Summary, typename Step, typename Finish>
Summary WithBar(const char* label, const char* unit,
                const ProgressDisplay& display, ProgressCallback* progress,
                Step step, const Finish& finish) {
  ProgressBar bar(label, unit, stderr, display.show ? display.interactive : 0);
  if (display.show) *progress = bar.Callback();
  Summary summary = step();
  if (display.show && finish) bar.Finish(finish(summary));
  return summary;
}

}  // namespace

ExtractionSummary ExtractStep(
    const PriorsInput& input, const std::string& database,
    ExtractionOptions options, int num_threads, const ProgressDisplay& display,
    const std::function<std::string(const ExtractionSummary&)>& finish) {
  options.num_threads = num_threads;
  return WithBar<ExtractionSummary>(
      "extract", "images", display, &options.progress,
      [&] { return ExtractFeatures(input, database, options); }, finish);
}

MatchSummary MatchStep(
    const std::string& database, const std::string& pairs,
    MatchStageOptions options, int num_threads, const ProgressDisplay& display,
    const std::function<std::string(const MatchSummary&)>& finish) {
  options.num_threads = num_threads;
  return WithBar<MatchSummary>(
      "match", "pairs", display, &options.progress,
      [&] { return MatchPairs(database, pairs, options); }, finish);
}

MapSummary MapStep(
    const MapInput& input, MapStageOptions options, int num_threads,
    const ProgressDisplay& display,
    const std::function<std::string(const MapSummary&)>& finish) {
  options.num_threads = num_threads;
  return WithBar<MapSummary>(
      "map", "images", display, &options.mapper.progress,
      [&] { return MapDatabase(input, options); }, finish);
}

}  // namespace obsfm
