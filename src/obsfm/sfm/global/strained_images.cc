#include "obsfm/sfm/global/strained_images.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "obsfm/util/median.h"
#include "obsfm/util/threading.h"

namespace obsfm {
namespace {

// The strained images and the images sharing at least min_shared_points
// points with them, the most shared first up to max_images.
std::set<int64_t> StrainedRegion(const StrainedImagesOptions& options,
                                 const Reconstruction& rec,
                                 const std::set<int64_t>& strained) {
  std::map<int64_t, int> shared;
  std::set<int64_t> seen_points;
  for (const int64_t id : strained) {
    for (const int64_t pid : rec.images.at(id).point3D_ids) {
      if (pid < 0 || !seen_points.insert(pid).second) continue;
      std::set<int64_t> observers;
      for (const TrackElement& e : rec.point(pid).track) {
        if (!strained.count(e.image_id)) observers.insert(e.image_id);
      }
      for (const int64_t o : observers) ++shared[o];
    }
  }
  std::vector<std::pair<int, int64_t>> by_count;
  for (const auto& [id, n] : shared) {
    if (n >= options.min_shared_points) by_count.push_back({n, id});
  }
  std::sort(by_count.rbegin(), by_count.rend());
  std::set<int64_t> region = strained;
  for (const auto& [n, id] : by_count) {
    if (region.size() >= static_cast<size_t>(options.max_images)) break;
    region.insert(id);
  }
  return region;
}

}  // namespace

std::map<int64_t, double> ImageReprojectionRmse(const Reconstruction& rec,
                                                int num_threads) {
  const std::vector<int64_t> ids = rec.RegisteredImageIds();
  std::vector<double> rmse(ids.size(), 0.0);
  ParallelFor(ids.size(), ResolveNumThreads(num_threads),
              [&](size_t begin, size_t end) {
                for (size_t i = begin; i < end; ++i) {
                  const SfmImage& image = rec.images.at(ids[i]);
                  double sum2 = 0;
                  size_t n = 0;
                  for (uint32_t f = 0; f < image.point3D_ids.size(); ++f) {
                    const int64_t pid = image.point3D_ids[f];
                    if (pid < 0) continue;
                    const double e = rec.ReprojectionError(
                        rec.point(pid).xyz, TrackElement{ids[i], f});
                    sum2 += e * e;
                    ++n;
                  }
                  rmse[i] = n ? std::sqrt(sum2 / n) : 0.0;
                }
              });
  std::map<int64_t, double> out;
  for (size_t i = 0; i < ids.size(); ++i) out[ids[i]] = rmse[i];
  return out;
}

void StrainedImagesOptions::Check() const {
  if (!(rmse_ratio > 1) || min_shared_points < 1 || max_images < 1) {
    throw std::invalid_argument(
        "strained images: rmse_ratio > 1, min_shared_points >= 1 and "
        "max_images >= 1 needed");
  }
  ba.Check();
}

StrainedImagesResult AdjustStrainedImages(const StrainedImagesOptions& options,
                                          Reconstruction* rec) {
  options.Check();
  StrainedImagesResult result;
  std::vector<double> values;
  const std::map<int64_t, double> rmse =
      ImageReprojectionRmse(*rec, options.ba.num_threads);
  for (const auto& [id, r] : rmse) {
    if (r > 0) values.push_back(r);
  }
  if (values.empty()) return result;
  result.median_rmse_px = Median(values);
  result.bound_px = options.rmse_ratio * result.median_rmse_px;
  for (const auto& [id, r] : rmse) {
    if (r > result.bound_px) result.strained.insert(id);
  }
  if (result.strained.empty()) return result;
  BundleAdjustmentConfig config;
  config.variable_images = StrainedRegion(options, *rec, result.strained);
  for (const int64_t id : config.variable_images) {
    if (!result.strained.count(id)) result.neighbours.insert(id);
  }
  BundleAdjustmentOptions ba = options.ba;
  ba.max_images_sparse = std::max(ba.max_images_sparse, options.max_images);
  result.ba = BundleAdjust(ba, config, rec);
  return result;
}

}  // namespace obsfm
