#include "obsfm/sfm/georeferencing/flight_track.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace obsfm {

void FlightTrackOptions::Check() const {
  if (!(min_gap_s >= 0) || !(max_gap_s > min_gap_s)) {
    throw std::invalid_argument(
        "FlightTrackOptions: need 0 <= min_gap_s < max_gap_s");
  }
}

namespace {

struct Fix {
  double time_s;
  Eigen::Vector3d position;
  int64_t image_id;
};

// The images with a capture time and a GNSS prior, by time (then id).
std::vector<Fix> FixesByTime(const Reconstruction& rec) {
  std::vector<Fix> fixes;
  for (const auto& [id, image] : rec.images) {
    if (image.capture_time_s && image.prior_center &&
        std::isfinite(*image.capture_time_s)) {
      fixes.push_back({*image.capture_time_s, *image.prior_center, id});
    }
  }
  std::sort(fixes.begin(), fixes.end(), [](const Fix& a, const Fix& b) {
    return a.time_s != b.time_s ? a.time_s < b.time_s : a.image_id < b.image_id;
  });
  return fixes;
}

// The nearest fix before (step -1) or after (+1) fixes[i] that is another
// exposure and within max_gap_s; -1 when none.
long Neighbour(const std::vector<Fix>& fixes, size_t i, int step,
               const FlightTrackOptions& options) {
  for (long j = static_cast<long>(i) + step;
       j >= 0 && j < static_cast<long>(fixes.size()); j += step) {
    const double dt = std::abs(fixes[j].time_s - fixes[i].time_s);
    if (dt > options.max_gap_s) return -1;
    if (dt > options.min_gap_s) return j;
  }
  return -1;
}

}  // namespace

size_t SetTrackVelocities(const FlightTrackOptions& options,
                          Reconstruction* reconstruction) {
  options.Check();
  const std::vector<Fix> fixes = FixesByTime(*reconstruction);
  size_t set = 0;
  for (size_t i = 0; i < fixes.size(); ++i) {
    const long before = Neighbour(fixes, i, -1, options);
    const long after = Neighbour(fixes, i, +1, options);
    if (before < 0 && after < 0) continue;
    const Fix& a = fixes[before >= 0 ? before : i];
    const Fix& b = fixes[after >= 0 ? after : i];
    reconstruction->images.at(fixes[i].image_id).track_velocity =
        (b.position - a.position) / (b.time_s - a.time_s);
    ++set;
  }
  return set;
}

std::vector<CaptureInterval> ShortestCaptureIntervals(
    const FlightTrackOptions& options, const Reconstruction& reconstruction) {
  std::map<int64_t, std::vector<std::pair<double, const SfmImage*>>> by_camera;
  for (const auto& [id, image] : reconstruction.images) {
    const SfmCamera& camera = reconstruction.cameras.at(image.camera_id);
    if (camera.RollingShutter() && image.capture_time_s &&
        std::isfinite(*image.capture_time_s)) {
      by_camera[image.camera_id].push_back({*image.capture_time_s, &image});
    }
  }
  std::vector<CaptureInterval> out;
  for (auto& [camera_id, times] : by_camera) {
    std::sort(times.begin(), times.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    CaptureInterval shortest{camera_id, std::numeric_limits<double>::infinity(),
                             "", ""};
    for (size_t i = 1; i < times.size(); ++i) {
      const double dt = times[i].first - times[i - 1].first;
      if (dt > options.min_gap_s && dt < shortest.interval_s) {
        shortest = {camera_id, dt, times[i - 1].second->name,
                    times[i].second->name};
      }
    }
    if (std::isfinite(shortest.interval_s)) out.push_back(shortest);
  }
  return out;
}

}  // namespace obsfm
