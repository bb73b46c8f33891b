#pragma once

#include <string>

#include "obsfm/cluster/links.h"
#include "obsfm/feature/sift.h"
#include "obsfm/image/image_file.h"
#include "obsfm/matching/matcher.h"
#include "obsfm/matching/pair_matching.h"

namespace obsfm {

// What a worker computes with: the same options as the coordinator's (every
// rank parses the same command line).
struct WorkerSetup {
  ImageReadOptions image;
  SiftExtractionOptions sift;
  MatchingOptions matcher;
  PairMatchingOptions pair_matching;  // verification, guidance by priors
  int num_threads = 0;                // 0: all cores
  // Images in flight stay within it (0: half of the physical memory).
  size_t memory_budget_bytes = 0;
  // The extraction and matching settings the results depend on
  // (pipeline's ExtractionSettings and MatchingSettings), sent in the
  // hello: the coordinator refuses workers whose settings differ.
  std::string settings;
};

// A worker of a distributed run: says hello, then extracts the images and
// matches the batches the coordinator sends (threads in parallel, results
// sent as they finish) until it says stop. A failure is sent to the
// coordinator as an error message (which fails the run), then rethrown.
void ServeCoordinator(CoordinatorLink& link, const WorkerSetup& setup);

}  // namespace obsfm
