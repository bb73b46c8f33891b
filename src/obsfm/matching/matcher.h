#pragma once

#include <memory>

#include "obsfm/feature/sift.h"
#include "obsfm/feature/types.h"

namespace obsfm {

// Descriptor matching with COLMAP 3.8's defaults (SiftMatchingOptions).
struct MatchingOptions {
  ComputeBackend backend = ComputeBackend::kAuto;
  double max_ratio = 0.8;     // Lowe's ratio on angular descriptor distance
  double max_distance = 0.7;  // radians between unit descriptors
  bool cross_check = true;

  void Check() const;  // throws std::invalid_argument
};

class FeatureMatcher {
 public:
  virtual ~FeatureMatcher() = default;
  // As FeatureExtractor::Create: `auto` takes the best available backend,
  // an unavailable explicit one throws std::runtime_error.
  static std::unique_ptr<FeatureMatcher> Create(const MatchingOptions& options);
  virtual ComputeBackend backend() const = 0;
  // Matches of descriptors1 to descriptors2 (idx1 into the first).
  virtual FeatureMatches Match(
      const FeatureDescriptors& descriptors1,
      const FeatureDescriptors& descriptors2) const = 0;

 protected:
  explicit FeatureMatcher(const MatchingOptions& options) : options_(options) {}
  MatchingOptions options_;
};

}  // namespace obsfm
