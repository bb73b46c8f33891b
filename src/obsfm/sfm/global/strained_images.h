#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <vector>

#include "obsfm/scene/reconstruction.h"
#include "obsfm/sfm/bundle_adjustment/bundle_adjustment.h"

namespace obsfm {

// Per registered image its reprojection RMSE over its observations
// (pixels; 0 for an image without any).
std::map<int64_t, double> ImageReprojectionRmse(const Reconstruction& rec,
                                                int num_threads = 0);

// A global adjustment can leave a weakly tied region off and not see it
// (a chain of images at a strip's start of a large block): the filter takes
// their observations that disagree (over 4 px), the adjustment converges
// without them, and the retriangulation after it gives them back at a few
// pixels, while the tracks fit the true cameras. Such images stand out by
// their RMSE against the median image's; adjusted again with their
// neighbours and the rest held, by a direct solver on that small problem,
// they settle.
struct StrainedImagesOptions {
  // Strained: an image RMSE above this many times the median image's.
  double rmse_ratio = 1.2;
  // Neighbours: the images sharing at least this many points with the
  // strained ones, the most shared first, up to max_images in all (more add
  // time, not accuracy). Every observation of their points enters: with
  // only some from the held images a point moves off the others and strains
  // more images.
  int min_shared_points = 20;
  int max_images = 200;
  // The adjustment (a direct solver: dense Schur up to its
  // max_images_dense, sparse above, up to max_images).
  BundleAdjustmentOptions ba;

  void Check() const;  // throws std::invalid_argument
};

struct StrainedImagesResult {
  double median_rmse_px = 0, bound_px = 0;
  std::set<int64_t> strained;    // image ids
  std::set<int64_t> neighbours;  // adjusted with them
  BundleAdjustmentSummary ba;    // none run when nothing is strained
};

// The strained images and their neighbours adjusted (poses and their
// points; the intrinsics held), the rest held.
StrainedImagesResult AdjustStrainedImages(const StrainedImagesOptions& options,
                                          Reconstruction* rec);

}  // namespace obsfm
