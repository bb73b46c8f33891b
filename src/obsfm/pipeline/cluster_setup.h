#pragma once

// What a distributed run's workers compute with, from the stages' options.
#include "obsfm/cluster/worker.h"
#include "obsfm/pipeline/extract_stage.h"
#include "obsfm/pipeline/match_stage.h"

namespace obsfm {

// The worker's setup for `extraction` and `matching` (a subcommand that
// runs one stage passes the other's defaults), with the settings line its
// hello carries.
WorkerSetup ClusterWorkerSetup(const ImageReadOptions& image,
                               const ExtractionOptions& extraction,
                               const MatchStageOptions& matching,
                               int num_threads);

}  // namespace obsfm
