// obsfm map
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "obsfm/exe/commands.h"
#include "obsfm/exe/flags.h"
#include "obsfm/pipeline/map_stage.h"
#include "obsfm/pipeline/workspace.h"
#include "obsfm/scene/colmap_camera.h"
#include "obsfm/util/error.h"
#include "obsfm/util/progress.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/timer.h"

namespace fs = std::filesystem;

namespace obsfm::cli {

namespace {

// The incremental mapper's thresholds.
void AddIncrementalMapperFlags(CLI::App* cmd, IncrementalMapperOptions& m) {
  cmd->add_option("--init-min-inliers", m.init_min_num_inliers,
                  "initial pair: track-consistent inliers")
      ->capture_default_str()
      ->check(CheckedBy(&IncrementalMapperOptions::init_min_num_inliers));
  cmd->add_option("--init-min-tri-angle", m.init_min_tri_angle_deg,
                  "initial pair: median triangulation angle, degrees")
      ->capture_default_str()
      ->check(CheckedBy(&IncrementalMapperOptions::init_min_tri_angle_deg));
  cmd->add_option("--abs-pose-min-inliers", m.abs_pose_min_num_inliers,
                  "registration: 2D-3D inliers")
      ->capture_default_str()
      ->check(CheckedBy(&IncrementalMapperOptions::abs_pose_min_num_inliers));
  cmd->add_option("--prior-pose-min-inliers", m.prior_pose_min_num_inliers,
                  "registration of an image with a GNSS prior: as few 2D-3D "
                  "inliers as this when its pose agrees with its GNSS and "
                  "attitude priors (0 = never)")
      ->capture_default_str()
      ->check(CheckedBy(&IncrementalMapperOptions::prior_pose_min_num_inliers));
  cmd->add_option("--local-ba-every", m.local_ba_every,
                  "local bundle adjustment after every N registrations (0 = "
                  "none)")
      ->capture_default_str()
      ->check(CheckedBy(&IncrementalMapperOptions::local_ba_every));
  cmd->add_option("--max-reprojection-error", m.filter_max_error_px,
                  "observations above this are filtered, pixels")
      ->capture_default_str()
      ->check(CheckedBy(&IncrementalMapperOptions::filter_max_error_px));
  cmd->add_option("--min-tri-angle", m.filter_min_tri_angle_deg,
                  "points below this triangulation angle are filtered, degrees")
      ->capture_default_str()
      ->check(CheckedBy(&IncrementalMapperOptions::filter_min_tri_angle_deg));
}

void AddGcpSigmaFlags(CLI::App* cmd, GroundControlOptions& g) {
  cmd->add_option("--gcp-sigma-xy", g.sigma_xy_m,
                  "survey standard deviation of the control points, "
                  "horizontal, metres")
      ->capture_default_str()
      ->check(CheckedBy(&GroundControlOptions::sigma_xy_m));
  cmd->add_option("--gcp-sigma-z", g.sigma_z_m,
                  "survey standard deviation of the control points, "
                  "vertical, metres")
      ->capture_default_str()
      ->check(CheckedBy(&GroundControlOptions::sigma_z_m));
}

// The final adjustments' options: rig constraints, the GNSS adjustment.
void AddFinalAdjustmentFlags(CLI::App* cmd, MapStageOptions& options) {
  // Without what they act on they would be accepted and do nothing.
  CLI::Option* rig_constraints =
      cmd->add_flag("--rig-constraints", options.rig_constraints,
                    "final adjustments with one pose per rig exposure (POS "
                    "file and rig)");
  if (CLI::Option* rig = cmd->get_option_no_throw("--rig")) {
    rig_constraints->needs(rig);
  }
  cmd->add_flag("--refine-rig", options.refine_cam_from_rig,
                "with --rig-constraints, also refine each camera's pose in "
                "the rig")
      ->needs(rig_constraints);
  cmd->add_flag("!--no-gnss-ba", options.gnss_bundle_adjustment,
                "no bundle adjustment with the GNSS priors after the "
                "similarity");
}

// The GNSS sigmas from the POS file and the ENU origin of the priors (the
// positions themselves come from the database), and the repair's
// candidates: the Reduced-TCN of the default selection (every pair matched
// so far counts as selected). Images without a GNSS frame map without.
void AddPriorsFromFlags(const PriorFlags& flags, const MapStageOptions& options,
                        MapInput* input) {
  std::optional<PriorBlock> priors;
  try {
    priors = LoadPriors(flags.ToInput());
  } catch (const InputError& e) {
    if (!flags.pos.empty()) throw;
    spdlog::warn("map: no GNSS frame from the images ({})", e.what());
  }
  if (!priors) return;
  AddPriorsToMapInput(*priors, options, input);
  if (options.repair.enabled) {
    input->repair_candidates =
        RepairCandidates(*priors, PairSelectionOptions{});
  }
}

void PrintMapSummary(const MapSummary& s, const std::string& out) {
  const ModelStats best = s.models.empty() ? ModelStats{} : s.models[0];
  fmt::print("images: {} of {} oriented in {} model{}\n", best.images,
             s.images_total, s.models.size(), s.models.size() == 1 ? "" : "s");
  fmt::print(
      "points: {}, observations {}, mean track length {:.2f}, "
      "reprojection RMSE {:.3f} px\n",
      best.points, best.observations, best.mean_track_length,
      best.reprojection_rmse_px);
  if (s.repair.ran) {
    fmt::print("repair: {} weak images, {} pairs added, {} still weak\n",
               s.repair.weak_images.size(), s.repair.pairs_added,
               s.repair.still_weak);
  }
  if (s.georeferenced) {
    fmt::print("georeferenced to {} GNSS priors ({} inliers, RMSE {:.2f} m)\n",
               s.georeference.images_with_priors, s.georeference.inliers,
               s.georeference.rmse_m);
  }
  if (s.has_gcps) {
    const GroundControlReport& g = s.ground_control;
    fmt::print(
        "GCP: {} control, {} check points; RMSE control X {:.3f} Y {:.3f} "
        "Z {:.3f} m, check X {:.3f} Y {:.3f} Z {:.3f} m\n",
        g.control_used, g.check_used, g.control_rmse_m.x(),
        g.control_rmse_m.y(), g.control_rmse_m.z(), g.check_rmse_m.x(),
        g.check_rmse_m.y(), g.check_rmse_m.z());
  }
  for (const auto& [name, why] : s.unregistered) {
    fmt::print("  not oriented {}: {}\n", name, why);
  }
  PrintWarnings(s.warnings);
  std::string times;
  for (const auto& [stage, seconds] : s.timings_s) {
    times +=
        fmt::format("{}{} {:.2f} s", times.empty() ? "" : ", ", stage, seconds);
  }
  fmt::print("time: {}\n", times);
  fmt::print("wrote {}/sparse/ and {}/summary.json\n", out, out);
}

}  // namespace

void AddMapCommand(CLI::App& app, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "map",
      "SfM (incremental or global) + bundle adjustment + georeferencing");
  auto flags = std::make_shared<PriorFlags>();
  auto database = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto gcp = std::make_shared<std::string>();
  auto options = std::make_shared<MapStageOptions>();
  flags->Add(cmd, /*images_required=*/true);
  cmd->add_option(
         "--database", *database,
         "SQLite database (COLMAP's schema, 3.8 or 4.x) with verified pairs")
      ->required()
      ->check(kReadableFile);
  cmd->add_option("--out", *out, "output folder (sparse/, summary.json)")
      ->required();
  cmd->add_option("--gcp", *gcp, "ground control points (ODM gcp_list.txt)")
      ->check(kReadableFile);
  cmd->add_option("--colmap-camera-model", options->colmap_camera_model,
                  "COLMAP camera model of the exported model: auto (the "
                  "database's, larger when the refined camera needs it) or " +
                      Join(ColmapModelNames(), ", "))
      ->capture_default_str()
      ->check(CheckedBy(&MapStageOptions::colmap_camera_model));
  auto truth = std::make_shared<std::string>();
  auto truth_rig = std::make_shared<std::string>();
  AddTruthFlags(cmd, *truth, *truth_rig);
  AddGcpSigmaFlags(cmd, options->ground_control);
  AddIncrementalMapperFlags(cmd, options->mapper);
  AddMapperKindFlag(cmd, *options);
  AddRollingShutterFlag(cmd, *options);
  AddSelfCalibrationFlags(cmd, options->mapper);
  AddRepairFlags(cmd, options->repair);
  cmd->add_flag(
      "--single-model",
      [options](int64_t) { options->mapper.multiple_models = false; },
      "stop after the first model instead of mapping further components");
  AddFinalAdjustmentFlags(cmd, *options);
  cmd->callback([&run, flags, database, out, gcp, options, truth, truth_rig] {
    run = [flags, database, out, gcp, options, truth, truth_rig]() {
      MapInput input;
      input.database_path = *database;
      input.image_folder = flags->images;
      input.out_folder = *out;
      input.gcp_path = *gcp;
      AddPriorsFromFlags(*flags, *options, &input);
      if (!truth->empty()) {
        input.truth =
            ReadTruthFile(*truth, truth_rig->empty() ? flags->rig : *truth_rig);
      }
      // A run's workspace is the run's while it goes on: its lock is taken
      // (and refused, naming the holder) before anything is written there.
      FileLock lock;
      const fs::path lock_path = fs::path(*out) / Workspace::kLockName;
      if (fs::exists(lock_path)) lock = FileLock::Acquire(lock_path, *out);
      MakeOutputFolder(*out, input.database_path);
      options->num_threads = flags->threads;
      const MapSummary s = MapDatabase(input, *options);
      PrintMapSummary(s, *out);
      ThrowIfNoModel(s);
      return 0;
    };
  });
}

}  // namespace obsfm::cli
