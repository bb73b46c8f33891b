#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "obsfm/pipeline/repair_stage.h"
#include "obsfm/priors/image_priors.h"
#include "obsfm/sfm/bundle_adjustment/bundle_adjustment.h"
#include "obsfm/sfm/georeferencing/georeference.h"
#include "obsfm/sfm/georeferencing/ground_control.h"
#include "obsfm/sfm/global/global_mapper.h"
#include "obsfm/sfm/incremental/incremental_mapper.h"
#include "obsfm/sfm/model_comparison.h"

namespace obsfm {

struct MapStageOptions {
  // Step 0: more pairs for weakly connected images (with candidates in the
  // input; `--no-repair`).
  RepairOptions repair;
  // Step 2: incremental (the default) or global (needs GNSS priors; a block
  // without falls back to incremental with a warning). The global mapper
  // takes its triangulation, filtering, BA and self-calibration settings
  // from `mapper`.
  enum class MapperKind { kIncremental, kGlobal };
  MapperKind mapper_kind = MapperKind::kIncremental;
  IncrementalMapperOptions mapper;
  GlobalMapperOptions global;
  GeoreferenceOptions georeference;
  // After the similarity to the GNSS priors, a bundle adjustment with the
  // priors as weighted residuals (beyond the paper).
  bool gnss_bundle_adjustment = true;
  // Prior standard deviations when the POS file gives none (EXIF GNSS).
  double default_sigma_xy_m = 3.0;
  double default_sigma_z_m = 5.0;
  GroundControlOptions ground_control;
  // Beyond the paper: in the final adjustments (GNSS, GCP) the images of one
  // exposure share one rig pose; cam_from_rig estimated from the model and
  // optionally refined.
  bool rig_constraints = false;
  bool refine_cam_from_rig = false;
  // Step 6: the COLMAP camera model of the exported model: "auto", the
  // database camera's (a larger one when the refined camera needs it), or
  // a model name preferred over it.
  std::string colmap_camera_model = "auto";
  // Rolling shutter (`--rolling-shutter`): auto models every camera whose
  // readout time the database holds (rig file, XMP, the camera table); on
  // requires one for every camera; off models every camera as a global
  // shutter.
  enum class RollingShutterMode { kAuto, kOn, kOff };
  RollingShutterMode rolling_shutter = RollingShutterMode::kAuto;
  int num_threads = 0;

  void Check() const;
};

// "auto", "on", "off" (nullopt for other text).
std::optional<MapStageOptions::RollingShutterMode> RollingShutterModeFromName(
    const std::string& name);
const char* RollingShutterModeName(MapStageOptions::RollingShutterMode mode);

struct ModelStats {
  size_t images = 0, points = 0, observations = 0;
  double mean_track_length = 0, reprojection_rmse_px = 0;
};

// A camera of the largest model (final intrinsics beside its prior) and
// what self-calibration did with it.
struct CameraReport {
  SfmCamera camera;
  CameraCalibrationState calibration;
};

struct MapSummary {
  size_t images_total = 0;
  size_t pairs_selected = 0;  // pairs with matches in the database
  size_t pairs_verified = 0;  // usable two-view geometries
  size_t tracks = 0;
  std::vector<ModelStats> models;  // largest first; [0] is `sparse/`
  std::map<std::string, std::string> unregistered;  // name: why
  MapperSummary mapper;
  std::string mapper_kind = "incremental";  // the one that ran
  GlobalMapperReport global;                // when global
  std::vector<CameraReport> cameras;
  bool georeferenced = false;
  GeoreferenceResult georeference;
  BundleAdjustmentSummary gnss_ba;
  bool has_gcps = false;
  // The database's prior positions were COLMAP's GPS degrees (converted).
  bool colmap_gps_priors = false;
  std::string gcp_crs;  // the GCP file's coordinate system
  GroundControlReport ground_control;
  std::optional<Eigen::Vector2d> enu_origin_lat_lon;      // of the output frame
  std::vector<std::pair<std::string, double>> timings_s;  // stage: seconds
  RepairSummary repair;
  std::vector<std::string> warnings;
  std::string backend = "cpu";  // of feature extraction and matching
  // Rolling shutter: the mode, and the images of the largest model whose
  // velocities the adjustments held at zero.
  std::string rolling_shutter = "auto";
  std::vector<std::string> motion_held;
  // Images with a velocity from the GNSS track (capture times).
  size_t track_velocities = 0;
  // Against the true poses, when given (synthetic data).
  std::optional<PoseComparison> ground_truth;
};

// Inputs of `obsfm map`.
struct MapInput {
  std::string database_path;
  std::string image_folder;  // for point colours (optional)
  std::string out_folder;
  // Per image name: GNSS sigmas from the POS file (xy, z), when known.
  std::map<std::string, std::pair<double, double>> prior_sigmas;
  // Capture times by image name, seconds (POS `time`, EXIF
  // DateTimeOriginal): the GNSS track's velocities for rolling shutter.
  std::map<std::string, double> capture_times;
  // Ground control (ODM gcp_list.txt), optional, and the origin of the ENU
  // frame of the database's prior positions (the priors stage's), when the
  // priors are geodetic; without it the GCPs define the frame.
  std::string gcp_path;
  // Per image name: its exposure (images of one rig exposure share it).
  std::map<std::string, int64_t> exposures;
  std::optional<Eigen::Vector2d> enu_origin_lat_lon;
  // True camera poses by image name (synthetic data): the largest model is
  // compared with them after a similarity.
  std::map<std::string, PoseSample> truth;
  // Images skipped by earlier stages (missing, unreadable): their GCP
  // observations are ignored with a warning instead of being an error.
  std::set<std::string> dropped_images;
  // Map with these pairs of the database only (pair ids; empty: all).
  std::set<uint64_t> only_pairs;
  // The repair's candidates (RepairCandidates; none: no repair) and the
  // pair ids of the selection it adds to (empty: all matched pairs).
  std::vector<RepairCandidate> repair_candidates;
  std::set<uint64_t> selected_pairs;
};

// GNSS sigmas, exposures and the ENU origin of the priors, for MapDatabase.
void AddPriorsToMapInput(const PriorBlock& block,
                         const MapStageOptions& options, MapInput* input);

// True poses from a POS-format truth file and its rig (synthetic data).
std::map<std::string, PoseSample> ReadTruthFile(const std::string& truth_path,
                                                const std::string& rig_path);

// Stage 5 in numbered, timed steps: (0) repair (RepairWeakImages), (1) tracks
// from the database, (2) incremental mapping with local and global BA (or
// the global mapper, whose models are in the GNSS frame already: no 3 and
// 4 unless rig constraints ask for 4), (3) similarity to the GNSS priors,
// (4) BA with the priors, (4b) absolute BA with
// ground control points and their residuals, (5) colours, (6) export (with GCPs
// also georeferenced/cameras.csv and points.ply in the GCP file's CRS): sparse/
// (COLMAP text model of the largest model; further models in sparse/N/),
// sparse/points.ply and summary.json. Too few matches, a split block or
// images without pairs are reported in the summary, not errors.
MapSummary MapDatabase(const MapInput& input, const MapStageOptions& options);

// summary.json of the spec (and the extras above).
std::string MapSummaryToJson(const MapSummary& summary);

}  // namespace obsfm
