#pragma once

#include <string>
#include <vector>

#include "obsfm/scene/reconstruction.h"

namespace obsfm {

// The aircraft's velocity along its GNSS track, from the capture times and
// GNSS positions of the exposures: what a rolling-shutter image's linear
// velocity is pulled towards and held at.
struct FlightTrackOptions {
  // Exposures further apart than this give no velocity: a turn between
  // strips, a pause, or a camera that hovers to shoot (the track then
  // shows a speed it did not have at the capture).
  double max_gap_s = 3.0;
  // Exposures closer than this are one exposure (the cameras of a rig).
  double min_gap_s = 0.05;

  void Check() const;  // throws std::invalid_argument
};

// For each image with a capture time and a GNSS prior: the track's
// velocity at its capture (ENU, m/s), by the central difference of the
// exposures before and after it, or the one-sided one at a strip's end;
// none when neither is within max_gap_s. Returns how many images got one.
size_t SetTrackVelocities(const FlightTrackOptions& options,
                          Reconstruction* reconstruction);

// Per rolling-shutter camera whose images have capture times: the shortest
// interval between two of its exposures (more than min_gap_s apart), and
// the two images.
struct CaptureInterval {
  int64_t camera_id = -1;
  double interval_s = 0;
  std::string image1, image2;
};
std::vector<CaptureInterval> ShortestCaptureIntervals(
    const FlightTrackOptions& options, const Reconstruction& reconstruction);

}  // namespace obsfm
