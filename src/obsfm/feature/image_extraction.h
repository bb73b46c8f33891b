#pragma once

// One image's features from its file, wherever they are computed (a stage's
// thread or a cluster worker): no database.
#include <string>

#include "obsfm/compute/backend.h"
#include "obsfm/feature/sift.h"
#include "obsfm/image/image_file.h"
#include "obsfm/scene/features.h"

namespace obsfm {

// The camera an image must fit: its size and its rig camera's name.
struct ExpectedCamera {
  std::string id;
  int width = 0, height = 0;
};

// One image's features, wherever they are computed (no database).
struct ExtractedImage {
  std::string skip;         // why the image is skipped, or empty
  std::string fingerprint;  // of the file (ImageFileFingerprint)
  ComputeBackend backend = ComputeBackend::kCpu;  // that produced them
  bool cpu_fallback = false;      // a GPU extractor left it to the CPU path
  std::string extractor_backend;  // the extractor's (--backend)
  FeatureKeypoints keypoints;
  FeatureDescriptors descriptors{0, 128};
};

// Reads the image safely (image_file.h) and extracts its features; an
// unreadable image or one of another size is `skip`ped, not thrown.
ExtractedImage ExtractImage(const FeatureExtractor& extractor,
                            const std::string& path,
                            const ImageReadOptions& read,
                            const ExpectedCamera& camera);

}  // namespace obsfm
