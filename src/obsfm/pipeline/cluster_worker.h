#pragma once

#include "obsfm/cluster/links.h"
#include "obsfm/image/image_file.h"
#include "obsfm/pipeline/extract_stage.h"
#include "obsfm/pipeline/match_stage.h"

namespace obsfm {

// What a worker computes with: the same options as the coordinator's (every
// rank parses the same command line).
struct WorkerSetup {
  ImageReadOptions image;
  SiftExtractionOptions sift;
  MatchStageOptions matching;  // matcher and verification
  int num_threads = 0;         // 0: all cores
  // Images in flight stay within it (0: half of the physical memory).
  size_t memory_budget_bytes = 0;
};

// A worker of a distributed run: says hello, then extracts the images and
// matches the batches the coordinator sends (threads in parallel, results
// sent as they finish) until it says stop. A failure is sent to the
// coordinator as an error message (which fails the run), then rethrown.
void ServeCoordinator(CoordinatorLink& link, const WorkerSetup& setup);

}  // namespace obsfm
