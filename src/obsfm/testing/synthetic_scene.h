#pragma once

#include <map>
#include <string>

#include "obsfm/sfm/georeferencing/ground_control.h"
#include "obsfm/sfm/incremental/incremental_mapper.h"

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
  double pixel_noise = 0.5;    // sigma, pixels
  double outlier_ratio = 0.1;  // of every pair's matches
  double gnss_sigma_m = 2.0;   // prior centre noise (each axis)
  // Attitude prior noise (IMU and mount), degrees each axis: the priors
  // the global mapper starts from.
  double attitude_sigma_deg = 2.0;
  int min_shared_points = 20;  // pairs with fewer are left out
  // Keep only each image's K pairs with the most matches, the union over
  // all images: a sparse pair set about as dense as MST-Expansion's (K = 2:
  // about 2 pairs per image). 0: every pair.
  int pairs_per_image = 0;
  unsigned seed = 1;

  void Check() const;  // throws std::invalid_argument
};

struct SyntheticScene {
  MapperInput input;
  std::map<int64_t, Rigid3d> true_cam_from_world;
  std::map<int64_t, CameraIntrinsics> true_cameras;
  std::vector<Eigen::Vector3d> ground_points;  // on the terrain, in the truth
  Eigen::Vector2d block_min, block_max;        // exposure centres' extent
};

SyntheticScene MakeSyntheticScene(const SyntheticSceneOptions& options);

// Ground control and check points on the terrain inside the flown area,
// observed (with Gaussian pixel noise) in every true image that sees them;
// `known` is the truth.
std::vector<GroundControlPoint> MakeSyntheticGcps(const SyntheticScene& scene,
                                                  int num_control,
                                                  int num_check,
                                                  double pixel_noise,
                                                  unsigned seed);

// The scene's images registered at their true poses with the true
// intrinsics, and every track of min_track_length elements or more
// triangulated from them: a converged model up to the noise.
Reconstruction ModelAtTruth(const SyntheticScene& scene,
                            size_t min_track_length = 2);

// Adds an image of camera 1 with no features and no verified pair.
void AddImageWithoutPairs(SyntheticScene* scene, int64_t image_id,
                          const std::string& name);

struct PoseErrors {
  double center_rmse_m = 0, rotation_rmse_deg = 0;
};

// Errors of the registered images against the truth, after the similarity
// that best aligns the centres to it (align), or as they are (a model in the
// truth's frame already).
PoseErrors ErrorsAgainstTruth(const Reconstruction& reconstruction,
                              const SyntheticScene& scene, bool align = true);

}  // namespace obsfm
