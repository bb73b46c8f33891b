#pragma once

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "obsfm/cluster/traffic.h"
#include "obsfm/feature/image_extraction.h"
#include "obsfm/feature/sift.h"
#include "obsfm/io/database_schema.h"
#include "obsfm/pipeline/priors_stage.h"
#include "obsfm/util/progress.h"

namespace obsfm {

class WorkerLinks;

struct ExtractionOptions {
  SiftExtractionOptions sift;
  int num_threads = 0;  // images extracted at once (0 = all cores)
  // Fewer images are extracted at once when their estimated SIFT memory
  // would pass this (0: half of the physical memory).
  size_t memory_budget_bytes = 0;
  // The COLMAP camera model of the database's cameras: "auto" (the simplest
  // that holds the intrinsics: SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV)
  // or a name (ColmapModelNames), which must hold them.
  std::string colmap_camera_model = "auto";
  // The schema of a new database (database_schema.h); nullopt: 3.8. An
  // existing database keeps its own, and one of another schema than a
  // given one is refused.
  std::optional<DatabaseSchema> database_schema;
  ProgressCallback progress;  // (images done, images to do) of this run
  // A distributed run's workers (cluster/links.h), which then extract every
  // image (this process writes the database); none: extract here.
  WorkerLinks* workers = nullptr;

  void Check() const;  // throws std::invalid_argument
};

// Images extracted at once within the budget: at least 1, at most `threads`.
int ThreadsWithinMemory(int threads, size_t bytes_per_image,
                        size_t budget_bytes);

struct ExtractionSummary {
  std::string backend;  // the extractor's (--backend)
  // Images of this run by the backend that produced their features, and
  // those a GPU backend failed on (redone on the CPU path).
  std::map<std::string, size_t> images_by_backend;
  std::vector<std::string> cpu_fallback;
  size_t images_total = 0;
  size_t images_extracted = 0;  // in this run
  size_t images_already_done = 0;
  size_t features = 0;           // extracted in this run
  bool priors = false;           // the images have prior poses
  size_t priors_written = 0;     // image rows written now with prior poses
  std::string no_priors_reason;  // why there are none (images without GPS)
  // Images skipped: name and why (unreadable, too small).
  std::vector<std::pair<std::string, std::string>> skipped;
  double time_s = 0;
  ClusterTraffic cluster;  // of a distributed run
};

// The settings the features depend on, as one line (the backend, threads
// and tiling give the same features): recorded in the database, and in a
// run's workspace, so that features of other settings are never mixed.
std::string ExtractionSettings(const ExtractionOptions& options,
                               const ImageReadOptions& image);

// Stage 3: cameras (one row per rig camera, the COLMAP model of
// ExtractionOptions::colmap_camera_model with the rig's or EXIF's
// intrinsics), images (with the prior pose: cam_from_world
// rotation and the ENU camera centre) and SIFT features into a COLMAP 3.8
// database. Resumable: images that already have keypoints and descriptors
// are skipped; each image's features are committed in one transaction, so
// a crash loses at most the images in flight. Without a POS file and without
// GPS in the images, cameras come from EXIF and no priors are written.
// Features of other ExtractionSettings than the database's are refused.
ExtractionSummary ExtractFeatures(const PriorsInput& input,
                                  const std::string& database_path,
                                  const ExtractionOptions& options);

}  // namespace obsfm
