#pragma once

// The coordinator's side of a distributed extract and match: the work goes
// to the workers (worker.h), the results come back to this thread,
// which alone writes the database (through `commit`).
#include <cstddef>
#include <functional>
#include <utility>
#include <vector>

#include "obsfm/cluster/links.h"
#include "obsfm/cluster/protocol.h"
#include "obsfm/cluster/traffic.h"

namespace obsfm {

// The workers' hellos: received at the first call, kept in the links.
std::vector<WorkerHello> GreetWorkers(WorkerLinks& links);

// Extracts each task's image on some worker: images go out as workers free
// up, each with at most its threads (plus one) in flight and no more than
// its memory holds at `bytes_per_image`; commit(k, image) runs here as the
// k-th task's result arrives. A worker's error is thrown here.
ClusterTraffic ExtractOnWorkers(
    WorkerLinks& links, const std::vector<ExtractTask>& tasks,
    size_t bytes_per_image,
    const std::function<void(size_t, ExtractedImage&)>& commit);

// Matches and verifies the pairs on the workers, each its share of the
// match graph (graph/partition.h) in batches of `pairs_per_batch` (at least
// a worker's matcher batch), each with the features (from `load`, called
// here) of the images new to that worker and the list of those it needs no
// more; commit(pair) runs here for every pair.
ClusterTraffic MatchOnWorkers(
    WorkerLinks& links, const std::vector<std::pair<int64_t, int64_t>>& pairs,
    const FeatureSource& load, int pairs_per_batch,
    const std::function<void(MatchedPair&)>& commit);

}  // namespace obsfm
