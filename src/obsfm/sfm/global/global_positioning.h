#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <vector>

#include "obsfm/scene/reconstruction.h"
#include "obsfm/sfm/tracks.h"

namespace obsfm {

// Camera centres and points together from the tracks, with the rotations
// known (GLOMAP's global positioning): each observation says that the point
// lies along the viewing ray of its camera, |v - (X - c) / |X - c||, with v
// the unit ray in the world frame, robust. Beyond GLOMAP (which starts at
// random and solves BATA's form with a scale per ray against collapse), the
// GNSS centres start it and enter as priors weighted by their sigma, which
// fixes scale and frame: no collapse to guard against. (From a start
// without GNSS, centres chained along the view graph's spanning tree, it
// converged to cameras of one exposure metres apart on the synthetic
// oblique block: the global mapper needs GNSS priors.)
struct GlobalPositioningOptions {
  // The ray residual is an angle (radians, for small errors); its standard
  // deviation in pixels over the focal length.
  double ray_sigma_px = 1.0;
  // Huber loss on the rays, in sigmas: wrong matches joined into tracks.
  double loss_scale = 3.0;
  // GNSS priors (SfmImage::prior_center, prior_sigma): residuals and the
  // start; three or more images need one (images without are free).
  double prior_loss_scale = 3.0;  // Huber, in sigmas
  // Tracks used: those seen by at least min_track_length of the images,
  // for each image its longest max_tracks_per_image (the union): long
  // tracks tie many cameras together, and positions need no more.
  int min_track_length = 3;
  int max_tracks_per_image = 100;
  // Seeded, each track is first cut to the elements a robust triangulation
  // from the GNSS centres explains within this error (pixels: the start is
  // metres off, a wrong match hundreds of pixels).
  double seed_max_error_px = 40.0;
  int max_num_iterations = 100;
  int num_threads = 0;  // 0: all cores

  void Check() const;  // throws std::invalid_argument
};

struct GlobalPositioningSummary {
  size_t images = 0, images_with_prior = 0, tracks = 0, observations = 0;
  // RMS ray angle of the inlying observations (degrees), first and last.
  double initial_rms_deg = 0, final_rms_deg = 0;
  int iterations = 0;
  double time_s = 0;
};

// Of the tracks seen by at least min_length of `image_ids`, for each image
// its longest max_per_image (the union), in track order: long tracks tie
// many cameras together, and positions and intrinsics need no more.
std::vector<int32_t> SelectLongTracks(const Tracks& tracks,
                                      const std::vector<int64_t>& image_ids,
                                      int min_length, int max_per_image);

// Sets the translation of every image in `image_ids` of `reconstruction`
// from its rotation (already set, in the GNSS frame) and the estimated
// centre; points are not added (triangulation follows with the poses).
// Tracks' elements outside `image_ids` are ignored. Throws
// std::invalid_argument when fewer than three images have a GNSS prior.
GlobalPositioningSummary EstimateGlobalPositions(
    const GlobalPositioningOptions& options, const Tracks& tracks,
    const std::vector<int64_t>& image_ids, Reconstruction* reconstruction);

}  // namespace obsfm
