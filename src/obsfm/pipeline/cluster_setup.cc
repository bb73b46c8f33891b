#include "obsfm/pipeline/cluster_setup.h"

namespace obsfm {

WorkerSetup ClusterWorkerSetup(const ImageReadOptions& image,
                               const ExtractionOptions& extraction,
                               const MatchStageOptions& matching,
                               int num_threads) {
  WorkerSetup setup;
  setup.image = image;
  setup.sift = extraction.sift;
  setup.matcher = matching.matching;
  setup.pair_matching = matching.pair;
  setup.num_threads = num_threads;
  setup.memory_budget_bytes = extraction.memory_budget_bytes;
  setup.settings =
      ExtractionSettings(extraction, image) + " " + MatchingSettings(matching);
  return setup;
}

}  // namespace obsfm
