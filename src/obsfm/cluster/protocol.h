#pragma once

// The messages of a distributed run between the coordinator (the rank
// that owns the database) and its workers (cluster/links.h), and their
// bytes. A worker says hello (its threads and memory), then serves
// extraction tasks (one image each) and match batches (pairs, with the
// features of the images they need first and a list of the images no
// later batch of this worker needs) until stopped.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "obsfm/cluster/links.h"
#include "obsfm/feature/image_extraction.h"
#include "obsfm/matching/pair_matching.h"

namespace obsfm {

enum class ClusterKind : uint8_t {
  kHello = 1,                     // worker: WorkerHello
  kExtract = 2,                   // coordinator: ExtractTask
  kExtracted = 3,                 // worker: ExtractedImage
  kMatch = 4,                     // coordinator: MatchBatch
  kMatched = 5,                   // worker: MatchedBatch
  kError = kWorkerFailedKind,     // worker: what failed (text); the run fails
  kStop = kStopWorkerKind,        // coordinator: no more work
  kStopped = kWorkerStoppedKind,  // worker: its last message
};

struct WorkerHello {
  int threads = 1;
  uint64_t memory_budget_bytes = 0;  // for images in flight
  int pairs_per_call = 1;  // its matcher's batch (FeatureMatcher::batch_size)
  std::string matcher_backend;  // BackendName of its matcher
  // ExtractionSettings and MatchingSettings of its setup: every worker's
  // must be the coordinator's own worker's.
  std::string settings;
};

struct ExtractTask {
  std::string path;
  ExpectedCamera camera;
  uint64_t index = 0;  // the coordinator's, returned with the result
};

struct MatchBatch {
  uint64_t index = 0;
  // Features this worker does not hold yet, and those it may drop after
  // this batch.
  std::vector<std::pair<int64_t, std::shared_ptr<const ImageFeatures>>>
      new_images;
  std::vector<int64_t> release;
  std::vector<std::pair<int64_t, int64_t>> pairs;
};

struct MatchedBatch {
  uint64_t index = 0;
  std::vector<MatchedPair> pairs;
};

std::string Encode(const WorkerHello& hello);
std::string Encode(const ExtractTask& task);
std::string Encode(uint64_t index, const ExtractedImage& image);
std::string Encode(const MatchBatch& batch);
std::string Encode(const MatchedBatch& batch);

// Throw std::runtime_error on a malformed message.
WorkerHello DecodeHello(const std::string& bytes);
ExtractTask DecodeExtractTask(const std::string& bytes);
ExtractedImage DecodeExtracted(const std::string& bytes, uint64_t* index);
MatchBatch DecodeMatchBatch(const std::string& bytes);
MatchedBatch DecodeMatchedBatch(const std::string& bytes);

}  // namespace obsfm
