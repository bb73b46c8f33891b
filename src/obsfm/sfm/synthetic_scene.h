#pragma once

#include <map>

#include "obsfm/sfm/incremental_mapper.h"

namespace obsfm {

// A synthetic oblique block with exact ground truth, as the mapper's input:
// a five-camera rig (nadir and four 45-degree obliques, one intrinsics block
// each) flown in strips over terrain with relief and box buildings; points
// projected with distortion, Gaussian pixel noise, a share of the matches of
// every pair replaced by wrong ones, and noisy GNSS priors.
struct SyntheticSceneOptions {
  int strips = 3;
  int exposures_per_strip = 6;
  double flying_height_m = 100;
  double along_spacing_m = 20;
  double across_spacing_m = 35;
  bool oblique_rig = true;  // else nadir only
  int width = 1000, height = 750;
  double focal_px = 800;
  double k1 = -0.05, k2 = 0.01;
  double focal_prior_error = 0.02;  // the prior focal is off by this share
  int num_points = 4000;
  double pixel_noise = 0.5;     // sigma, pixels
  double outlier_ratio = 0.1;   // of every pair's matches
  double gnss_sigma_m = 2.0;    // prior centre noise (each axis)
  int min_shared_points = 20;   // pairs with fewer are left out
  unsigned seed = 1;
};

struct SyntheticScene {
  MapperInput input;
  std::map<int64_t, Rigid3d> true_cam_from_world;
  std::map<int64_t, CameraIntrinsics> true_cameras;
};

SyntheticScene MakeSyntheticScene(const SyntheticSceneOptions& options);

}  // namespace obsfm
