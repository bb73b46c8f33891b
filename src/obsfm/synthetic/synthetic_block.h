#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "obsfm/priors/camera_pose.h"
#include "obsfm/synthetic/flight_simulator.h"
#include "obsfm/synthetic/scene_renderer.h"
#include "obsfm/synthetic/urban_scene.h"

namespace obsfm {

// A rendered oblique block with exact ground truth: a five-camera rig
// (nadir, forward, backward, left, right at `oblique_angle_deg`) flown in a
// lawnmower pattern over an UrbanScene.
struct SyntheticBlockOptions {
  int image_width = 1000, image_height = 667;
  double sensor_width_mm = 23.4;  // Sony NEX-7 as in the paper's site 3
  double nadir_focal_mm = 16.0, oblique_focal_mm = 35.0;
  double oblique_angle_deg = 45.0;
  // A single nadir camera instead of the five-camera rig.
  bool nadir_only = false;
  // True lens distortion (the nadir's wide lens distorts more).
  double nadir_k1 = -0.05, nadir_k2 = 0.02, nadir_k3 = 0.0;
  double oblique_k1 = -0.02, oblique_k2 = 0.0;
  double flight_height_m = 120.0;
  int strips = 3;
  int exposures_per_strip = 6;
  double forward_overlap = 0.75, side_overlap = 0.6;  // of the nadir camera
  double strip_heading_deg = 0.0;
  double ground_elevation_m = 30.0;
  double origin_lat = 30.5280, origin_lon = 114.3570;
  // Flight log noise (POS file) and true attitude wobble.
  double sigma_xy_m = 1.0, sigma_z_m = 1.5, sigma_attitude_deg = 0.5;
  double attitude_wobble_deg = 2.0;
  double position_jitter_m = 0.0;  // irregular flight (see FlightPlanOptions)
  // The rig file the pipeline gets: focal lengths off by this factor and no
  // distortion (what a user knows before calibration).
  double rig_focal_error = 0.02;
  // The rig file carries the true distortion (a factory calibration) instead
  // of none.
  bool rig_distortion = false;
  // Per image: exposure gain N(1, lighting_jitter), sensor noise (grey
  // levels).
  double lighting_jitter = 0.08;
  float noise_sigma = 1.5f;
  // Ground control: points on open ground, seen in >= 2 images, the first
  // `gcp_control` as control, the rest check points; pixel noise sigma.
  int gcp_count = 10;
  int gcp_control = 4;
  double gcp_pixel_sigma = 0.5;
  // Rolling shutter: every camera reads its frame in readout_ms (0: a
  // global shutter; the rig files carry it) while the platform flies along
  // its strip at ground_speed_m_s and turns at a random rate of
  // turn_rate_deg_s standard deviation about each axis, drawn per exposure.
  // truth_motion.csv holds each image's velocities (rolling_shutter.h).
  double readout_ms = 0.0;
  double ground_speed_m_s = 12.0;
  double turn_rate_deg_s = 3.0;
  // Scene margin around the union of footprints, metres.
  double scene_margin_m = 40.0;
  UrbanSceneOptions scene;
  int jpeg_quality = 95;
  uint64_t seed = 5;
  int num_threads = 0;

  void Check() const;  // throws std::invalid_argument
};

// Paths of what RenderSyntheticBlock writes under its output folder.
struct SyntheticBlock {
  std::string folder;
  std::string images;        // images/*.jpg
  std::string pos;           // pos.csv: the noisy flight log
  std::string rig;           // rig.json: nominal cameras
  std::string truth;         // truth.csv: exact platform poses
  std::string truth_rig;     // truth_rig.json: exact cameras
  std::string gcp;           // gcp_list.txt (WGS84), empty without GCPs
  std::string truth_motion;  // truth_motion.csv, with a rolling shutter
  int num_images = 0;
  int num_gcps = 0, num_gcp_observations = 0;
  int num_triangles = 0, num_buildings = 0;
  double time_s = 0;
};

// The five-camera rig of the options: true intrinsics and mounts.
Rig SyntheticRig(const SyntheticBlockOptions& options);

// Renders every image and writes the files above; the scene is defined in
// the local ENU frame of the true positions (the priors stage's frame).
SyntheticBlock RenderSyntheticBlock(const SyntheticBlockOptions& options,
                                    const std::string& folder);

// The settings that make a block what it is (all but the thread count),
// as "key value" pairs: written beside the block as render_settings.txt.
std::string SyntheticBlockSettings(const SyntheticBlockOptions& options);

// The paths of a block rendered before into `folder` (truth_rig.json is
// written last), or nullopt when there is none. With `expected`, a block of
// other settings than its render_settings.txt records, or without that
// record, is an InputError naming the folder and what differs (a rerun
// would use it and say nothing); without, any is taken (a block put there
// on purpose).
std::optional<SyntheticBlock> ExistingSyntheticBlock(
    const std::string& folder, const SyntheticBlockOptions* expected = nullptr);

}  // namespace obsfm
