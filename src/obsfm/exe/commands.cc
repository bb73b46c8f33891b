#include "obsfm/exe/commands.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "compute_devices.h"
#include "obsfm/pipeline/eval_pipeline.h"
#include "obsfm/pipeline/extract_stage.h"
#include "obsfm/pipeline/map_stage.h"
#include "obsfm/pipeline/match_stage.h"
#include "obsfm/pipeline/pairs_stage.h"
#include "obsfm/pipeline/priors_stage.h"
#include "obsfm/pipeline/run_pipeline.h"
#include "obsfm/report/pair_figures.h"
#include "obsfm/synthetic/synthetic_block.h"
#include "obsfm/util/error.h"
#include "obsfm/util/progress.h"
#include "obsfm/util/text_file.h"
#include "obsfm/util/timer.h"

namespace fs = std::filesystem;

namespace obsfm {
namespace {

const std::vector<std::string> kMethods = {
    "mst-expansion", "mst", "reduced-tcn", "full-tcn", "knn", "exhaustive"};
const std::vector<std::string> kBackends = {"auto", "vulkan", "opencl", "cpu"};

// Options shared by the commands that read priors.
struct PriorFlags {
  std::string pos, rig, images;
  std::optional<double> ground_elevation;
  double max_range_factor = FootprintOptions().max_range_factor;
  int threads = 0;

  void Add(CLI::App* cmd, bool images_required = false) {
    cmd->add_option("--pos", pos, "POS file (CSV flight log)")
        ->check(CLI::ExistingFile);
    cmd->add_option("--rig", rig, "rig file (JSON cameras and mounts)")
        ->check(CLI::ExistingFile);
    auto* opt = cmd->add_option("--images", images, "image folder")
                    ->check(CLI::ExistingDirectory);
    if (images_required) opt->required();
    cmd->add_option("--ground-elevation", ground_elevation,
                    "mean ground elevation in the frame of the POS positions "
                    "(overrides the rig file)");
    cmd->add_option("--max-range-factor", max_range_factor,
                    "footprint rays are clipped at this many flight heights "
                    "from the nadir point")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->add_option("--threads", threads, "worker threads (0 = all cores)")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
  }

  PriorsInput ToInput() const {
    PriorsInput input;
    input.pos_path = pos;
    input.rig_path = rig;
    input.image_folder = images;
    input.options.ground_elevation = ground_elevation;
    input.options.footprint.max_range_factor = max_range_factor;
    input.options.num_threads = threads;
    return input;
  }
};

// Creates the output folder; refuses a path that is a file.
void MakeOutputFolder(const std::string& out) {
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) {
    throw InputError(out, 0, "exists and is not a folder");
  }
  fs::create_directories(out, ec);
  if (ec) throw InputError(out, 0, "cannot create folder: " + ec.message());
}

void PrintPriorSummary(const PriorBlock& block) {
  const Box2 extent = block.FootprintExtent();
  int clipped = 0;
  for (const auto& image : block.images) clipped += image.footprint.clipped;
  fmt::print("images: {} ({} exposures, {} rig camera{})\n",
             block.images.size(), block.NumExposures(),
             block.rig.cameras.size(),
             block.rig.cameras.size() == 1 ? "" : "s");
  fmt::print("ground plane: z = {:.2f} m ({})\n", block.ground_z,
             block.ground_source);
  if (!extent.IsEmpty()) {
    fmt::print(
        "footprint extent: {:.1f} m x {:.1f} m (east x north), x "
        "{:.1f}..{:.1f}, "
        "y {:.1f}..{:.1f} (local ENU)\n",
        extent.Width(), extent.Height(), extent.min.x(), extent.max.x(),
        extent.min.y(), extent.max.y());
  }
  fmt::print(
      "footprints: {} valid, {} invalid, {} clipped at the maximum range\n",
      block.images.size() - block.NumInvalidFootprints(),
      block.NumInvalidFootprints(), clipped);
}

// Flags of the pair selection, with the paper's defaults.
void AddPairSelectionFlags(CLI::App* cmd, PairSelectionOptions& o,
                           std::string& method, bool& no_sdc) {
  cmd->add_option("--method", method, "pair selection method")
      ->check(CLI::IsMember(kMethods))
      ->capture_default_str();
  cmd->add_flag("--no-sdc", no_sdc,
                "intersection tests against every other image (the exhaustive "
                "test), to check SDC");
  cmd->add_option("--max-misses", o.intertest.max_consecutive_misses,
                  "SDC: consecutive non-intersections that stop a search (T_I)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--overlap-ratio", o.intertest.overlap_ratio,
                  "SOC overlap ratio (R_o)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--weight-ratio", o.graph.weight_ratio,
                  "edge weight: share of the overlap area (R_w)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--eigenvalue-ratio", o.graph.eigenvalue_ratio,
                  "MST-Expansion eigenvalue ratio (R_e)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e9));
  cmd->add_option("--expansion-angle", o.graph.expansion_angle_deg,
                  "MST-Expansion region half-angle, degrees (alpha)")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 90.0));
  cmd->add_option("--expansion-threshold", o.graph.expansion_threshold,
                  "MST-Expansion connections per region (T_e)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("!--paper-graphs", o.keep_connected,
                "the paper's graphs exactly: no Full-TCN edges to join parts "
                "that SOC separates");
  cmd->add_option("--max-neighbors", o.intertest.max_neighbors,
                  "cap on neighbours one search visits")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--knn-neighbors", o.knn.max_num_neighbors,
                  "knn: nearest camera positions per image")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--knn-max-distance", o.knn.max_distance,
                  "knn: maximum distance, metres")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
}

void PrintPairSummary(const PriorBlock& block, const PairSelection& s) {
  fmt::print(
      "intersection tests: {} ({:.1f} per image{})\n", s.intersection_tests,
      block.images.empty()
          ? 0.0
          : static_cast<double>(s.intersection_tests) / block.images.size(),
      s.sdc ? "" : ", exhaustive test");
  fmt::print("pairs: full-tcn {}, reduced-tcn {}, mst {}, mst-expansion {}\n",
             s.full_tcn_pairs, s.reduced_tcn.size(), s.mst.size(),
             s.mst_expansion.size());
  fmt::print("selected ({}): {} pairs, {:.2f} per image\n", s.method,
             s.pairs.size(),
             block.images.empty()
                 ? 0.0
                 : static_cast<double>(s.pairs.size()) / block.images.size());
  const size_t components = s.components.sizes.size();
  if (components == 1) {
    fmt::print("components: 1 (every image connected)\n");
  } else {
    std::string sizes;
    for (size_t c = 0; c < std::min<size_t>(components, 10); ++c) {
      sizes += (c ? ", " : "") + std::to_string(s.components.sizes[c]);
    }
    fmt::print("components: {} (sizes {}{})\n", components, sizes,
               components > 10 ? ", ..." : "");
  }
}

void AddPairsCommand(CLI::App& app, std::function<int()>& run) {
  auto* cmd = app.add_subcommand("pairs", "match pair selection only");
  auto flags = std::make_shared<PriorFlags>();
  auto out = std::make_shared<std::string>();
  auto method = std::make_shared<std::string>("mst-expansion");
  auto no_sdc = std::make_shared<bool>(false);
  auto options = std::make_shared<PairSelectionOptions>();
  flags->Add(cmd);
  cmd->add_option("--out", *out, "output folder")->required();
  AddPairSelectionFlags(cmd, *options, *method, *no_sdc);
  cmd->callback([&run, flags, out, method, no_sdc, options] {
    run = [flags, out, method, no_sdc, options]() {
      Timer timer;
      options->method = ParsePairMethod(*method);
      options->intertest.use_sdc = !*no_sdc;
      options->intertest.num_threads = flags->threads;
      options->Check();
      const PriorBlock block = LoadPriors(flags->ToInput());
      const double priors_s = timer.ElapsedSeconds();
      const PairSelection selection = SelectPairs(block, *options);
      MakeOutputFolder(*out);
      WritePairSelection(block, selection, *options, *out);
      PrintPriorSummary(block);
      PrintPairSummary(block, selection);
      fmt::print("wrote {}/pairs.txt, pairs.json, footprints.csv{}\n", *out,
                 block.images.size() <= kFigureMaxImages ? " and figures" : "");
      fmt::print(
          "time: {:.2f} s (priors {:.2f} s, intersection tests {:.2f} s, "
          "match graph {:.2f} s)\n",
          timer.ElapsedSeconds(), priors_s, selection.time_intertest_s,
          selection.time_graph_s);
      return 0;
    };
  });
}

void AddExtractCommand(CLI::App& app, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "extract",
      "SIFT features into the database; cameras and prior positions from the "
      "rig/POS files (else EXIF)");
  auto flags = std::make_shared<PriorFlags>();
  auto database = std::make_shared<std::string>();
  auto backend = std::make_shared<std::string>("auto");
  auto device = std::make_shared<std::string>();
  auto options = std::make_shared<ExtractionOptions>();
  flags->Add(cmd, /*images_required=*/true);
  cmd->add_option("--database", *database,
                  "SQLite database (COLMAP 3.8 schema)")
      ->required();
  cmd->add_option("--backend", *backend, "compute backend")
      ->check(CLI::IsMember(kBackends))
      ->capture_default_str();
  cmd->add_option("--device", *device, "device index or name (GPU backends)");
  cmd->add_option("--max-image-size", options->sift.max_image_size,
                  "larger images are downsampled for detection")
      ->capture_default_str()
      ->check(CLI::Range(16, 100000));
  cmd->add_option("--max-features", options->sift.max_num_features,
                  "features per image before extra orientations")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--sift-tile-size", options->sift.tile_size,
                  "octaves larger than this are processed in tiles of this "
                  "size (octave pixels; same features, bounded memory; 0 = "
                  "whole octaves as COLMAP)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1 << 20));
  auto memory_mb = std::make_shared<size_t>(0);
  cmd->add_option("--max-memory-mb", *memory_mb,
                  "fewer images at once when their SIFT memory would pass this "
                  "(0 = half the physical memory)")
      ->capture_default_str();
  cmd->callback([&run, flags, database, backend, options, memory_mb] {
    run = [flags, database, backend, options, memory_mb]() {
      options->memory_budget_bytes = *memory_mb << 20;
      options->sift.backend = ParseBackend(*backend);
      options->num_threads = flags->threads;
      PriorsInput input = flags->ToInput();
      const ExtractionSummary s = ExtractFeatures(input, *database, *options);
      fmt::print("images: {} ({} extracted now, {} already done, {} skipped)\n",
                 s.images_total, s.images_extracted, s.images_already_done,
                 s.skipped.size());
      for (const auto& [name, why] : s.skipped) {
        fmt::print("  skipped {}: {}\n", name, why);
      }
      fmt::print(
          "features: {} ({:.0f} per image), backend {}, priors {}\n",
          s.features,
          s.images_extracted ? double(s.features) / s.images_extracted : 0.0,
          s.backend, s.priors ? "written" : "none");
      fmt::print("time: {:.2f} s\n", s.time_s);
      return 0;
    };
  });
}

void AddMatchCommand(CLI::App& app, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "match",
      "descriptor matching + geometric verification of the listed pairs");
  auto database = std::make_shared<std::string>();
  auto pairs = std::make_shared<std::string>();
  auto backend = std::make_shared<std::string>("auto");
  auto device = std::make_shared<std::string>();
  auto options = std::make_shared<MatchStageOptions>();
  cmd->add_option("--database", *database,
                  "SQLite database (COLMAP 3.8 schema)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--pairs", *pairs, "pair list, \"name1 name2\" a line")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--backend", *backend, "compute backend")
      ->check(CLI::IsMember(kBackends))
      ->capture_default_str();
  cmd->add_option("--device", *device, "device index or name (GPU backends)");
  cmd->add_option("--max-ratio", options->matching.max_ratio, "Lowe's ratio")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 1.0));
  cmd->add_option("--max-distance", options->matching.max_distance,
                  "descriptor distance, radians")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--flann-min-features", options->matching.flann_min_features,
                  "FLANN kd-trees instead of brute force when both images have "
                  "this many features (0 = always brute force)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag(
      "--no-watermark-test",
      [options](int64_t) { options->verification.detect_watermark = false; },
      "do not mark pairs matched only by a border translation as WATERMARK");
  cmd->add_option("--max-error", options->verification.max_error,
                  "RANSAC threshold, pixels")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--min-inliers", options->verification.min_num_inliers,
                  "verified pairs need this many inliers")
      ->capture_default_str()
      ->check(CLI::Range(8, 1000000));
  cmd->add_flag("--guided", options->guided_by_priors,
                "only candidates near the epipolar lines of the prior poses");
  cmd->add_option("--guided-max-angle", options->guided_max_angle_deg,
                  "half-width of the epipolar band, degrees")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 89.0));
  cmd->add_option("--threads", options->num_threads,
                  "worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->callback([&run, database, pairs, backend, options] {
    run = [database, pairs, backend, options]() {
      options->matching.backend = ParseBackend(*backend);
      const MatchSummary s = MatchPairs(*database, *pairs, *options);
      fmt::print("pairs: {} ({} matched now, {} already done), {} verified{}\n",
                 s.pairs_total, s.pairs_matched, s.pairs_already_done,
                 s.pairs_verified,
                 options->guided_by_priors
                     ? fmt::format(", {} guided by prior poses", s.pairs_guided)
                     : std::string());
      fmt::print(
          "matches: {} raw, {} inliers ({:.0f} per verified pair), backend "
          "{}\n",
          s.matches, s.inliers,
          s.pairs_verified ? double(s.inliers) / s.pairs_verified : 0.0,
          s.backend);
      fmt::print("time: {:.2f} s\n", s.time_s);
      return 0;
    };
  });
}

// Ground truth of synthetic blocks: summary.json gets "gt".
void AddTruthFlags(CLI::App* cmd, std::string& truth, std::string& truth_rig) {
  cmd->add_option("--truth", truth,
                  "true poses (POS format, e.g. a rendered block's "
                  "truth.csv): pose error after a similarity in summary.json")
      ->check(CLI::ExistingFile);
  cmd->add_option("--truth-rig", truth_rig,
                  "the rig of the truth file (default: --rig)")
      ->check(CLI::ExistingFile);
}

void AddMapCommand(CLI::App& app, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "map", "incremental SfM + bundle adjustment + georeferencing");
  auto flags = std::make_shared<PriorFlags>();
  auto database = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto gcp = std::make_shared<std::string>();
  auto options = std::make_shared<MapStageOptions>();
  flags->Add(cmd, /*images_required=*/true);
  cmd->add_option("--database", *database,
                  "SQLite database (COLMAP 3.8 schema) with verified pairs")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", *out, "output folder (sparse/, summary.json)")
      ->required();
  cmd->add_option("--gcp", *gcp, "ground control points (ODM gcp_list.txt)");
  auto truth = std::make_shared<std::string>();
  auto truth_rig = std::make_shared<std::string>();
  AddTruthFlags(cmd, *truth, *truth_rig);
  cmd->add_option("--gcp-sigma-xy", options->ground_control.sigma_xy_m,
                  "survey standard deviation of the control points, "
                  "horizontal, metres")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--gcp-sigma-z", options->ground_control.sigma_z_m,
                  "survey standard deviation of the control points, "
                  "vertical, metres")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  auto& m = options->mapper;
  cmd->add_option("--init-min-inliers", m.init_min_num_inliers,
                  "initial pair: track-consistent inliers")
      ->capture_default_str()
      ->check(CLI::Range(8, 1000000));
  cmd->add_option("--init-min-tri-angle", m.init_min_tri_angle_deg,
                  "initial pair: median triangulation angle, degrees")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--abs-pose-min-inliers", m.abs_pose_min_num_inliers,
                  "registration: 2D-3D inliers")
      ->capture_default_str()
      ->check(CLI::Range(4, 1000000));
  cmd->add_option("--local-ba-every", m.local_ba_every,
                  "local bundle adjustment after every N registrations (0 = "
                  "none)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-reprojection-error", m.filter_max_error_px,
                  "observations above this are filtered, pixels")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--min-tri-angle", m.filter_min_tri_angle_deg,
                  "points below this triangulation angle are filtered, degrees")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--refine-principal-point", m.ba.refine_principal_point,
                "self-calibration also refines cx, cy");
  cmd->add_flag("!--no-refine-focal", m.ba.refine_focal,
                "keep the focal lengths of the priors");
  cmd->add_flag("!--no-refine-distortion", m.ba.refine_radial,
                "keep k1, k2 of the priors");
  cmd->add_flag("--refine-tangential", m.ba.refine_tangential,
                "self-calibration also refines p1, p2");
  cmd->add_flag(
      "--single-model",
      [options](int64_t) { options->mapper.multiple_models = false; },
      "stop after the first model instead of mapping further components");
  cmd->add_flag("--rig-constraints", options->rig_constraints,
                "final adjustments with one pose per rig exposure (POS file "
                "and rig)");
  cmd->add_flag("--refine-rig", options->refine_cam_from_rig,
                "with --rig-constraints, also refine each camera's pose in "
                "the rig");
  cmd->add_flag("!--no-gnss-ba", options->gnss_bundle_adjustment,
                "no bundle adjustment with the GNSS priors after the "
                "similarity");
  cmd->callback([&run, flags, database, out, gcp, options, truth, truth_rig] {
    run = [flags, database, out, gcp, options, truth, truth_rig]() {
      MapInput input;
      input.database_path = *database;
      input.image_folder = flags->images;
      input.out_folder = *out;
      input.gcp_path = *gcp;
      {
        // GNSS sigmas from the POS file and the ENU origin of the priors
        // (the positions themselves come from the database).
        std::optional<PriorBlock> priors;
        try {
          priors = LoadPriors(flags->ToInput());
        } catch (const InputError& e) {
          if (!flags->pos.empty()) throw;
          spdlog::warn("map: no GNSS frame from the images ({})", e.what());
        }
        if (priors) AddPriorsToMapInput(*priors, *options, &input);
      }
      if (!truth->empty()) {
        input.truth =
            ReadTruthFile(*truth, truth_rig->empty() ? flags->rig : *truth_rig);
      }
      MakeOutputFolder(*out);
      options->num_threads = flags->threads;
      const MapSummary s = MapDatabase(input, *options);
      const ModelStats best = s.models.empty() ? ModelStats{} : s.models[0];
      fmt::print("images: {} of {} oriented in {} model{}\n", best.images,
                 s.images_total, s.models.size(),
                 s.models.size() == 1 ? "" : "s");
      fmt::print(
          "points: {}, observations {}, mean track length {:.2f}, "
          "reprojection RMSE {:.3f} px\n",
          best.points, best.observations, best.mean_track_length,
          best.reprojection_rmse_px);
      if (s.georeferenced) {
        fmt::print(
            "georeferenced to {} GNSS priors ({} inliers, RMSE {:.2f} m)\n",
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
      for (const std::string& w : s.warnings) {
        fmt::print(stderr, "warning: {}\n", w);
      }
      std::string times;
      for (const auto& [stage, seconds] : s.timings_s) {
        times += fmt::format("{}{} {:.2f} s", times.empty() ? "" : ", ", stage,
                             seconds);
      }
      fmt::print("time: {}\n", times);
      fmt::print("wrote {}/sparse/ and {}/summary.json\n", *out, *out);
      return 0;
    };
  });
}

// Flags of `run` shared with `demo`, and what they set in RunOptions.
struct RunFlags {
  std::string method = "mst-expansion";
  std::string backend = "auto";
  bool no_sdc = false;

  void Add(CLI::App* cmd, RunOptions& o) {
    cmd->add_option("--method", method, "pair selection method")
        ->check(CLI::IsMember(kMethods))
        ->capture_default_str();
    cmd->add_option("--backend", backend, "compute backend")
        ->check(CLI::IsMember(kBackends))
        ->capture_default_str();
    cmd->add_option("--max-image-size", o.extraction.sift.max_image_size,
                    "larger images are downsampled for detection")
        ->capture_default_str()
        ->check(CLI::Range(16, 100000));
    cmd->add_option("--max-features", o.extraction.sift.max_num_features,
                    "features per image before extra orientations")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->add_option("--threads", o.num_threads,
                    "worker threads (0 = all cores)")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--progress", o.progress,
                    "-1: bars on a terminal, lines otherwise; 0: none; 1: bars")
        ->capture_default_str()
        ->check(CLI::Range(-1, 1));
    cmd->add_flag("--no-sdc", no_sdc,
                  "intersection tests against every other image");
  }

  void Apply(RunOptions& o) const {
    o.pairs.method = ParsePairMethod(method);
    o.pairs.intertest.use_sdc = !no_sdc;
    o.pairs.intertest.num_threads = o.num_threads;
    o.extraction.sift.backend = ParseBackend(backend);
    o.matching.matching.backend = ParseBackend(backend);
  }
};

// The size of a rendered block (demo, eval).
void AddBlockFlags(CLI::App* cmd, SyntheticBlockOptions& block) {
  cmd->add_option("--strips", block.strips)
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  cmd->add_option("--exposures", block.exposures_per_strip,
                  "exposures per strip")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--width", block.image_width, "image width, pixels")
      ->capture_default_str()
      ->check(CLI::Range(64, 8000));
  cmd->add_option("--height", block.image_height, "image height, pixels")
      ->capture_default_str()
      ->check(CLI::Range(64, 8000));
  cmd->add_option("--seed", block.seed, "scene and flight seed")
      ->capture_default_str();
}

void PrintRunSummary(const RunSummary& s) {
  for (const std::string& w : s.warnings) {
    fmt::print(stderr, "warning: {}\n", w);
  }
  fmt::print("{}", RunBriefReport(s));
}

void AddRunCommand(CLI::App& app, std::function<int()>& run) {
  auto* cmd = app.add_subcommand("run", "the whole pipeline, resumable");
  auto o = std::make_shared<RunOptions>();
  auto flags = std::make_shared<RunFlags>();
  auto device = std::make_shared<std::string>();
  cmd->add_option("--images", o->images, "image folder")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--pos", o->pos, "POS file (CSV flight log)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--rig", o->rig, "rig file (JSON cameras and mounts)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--gcp", o->gcp, "ground control points (ODM gcp_list.txt)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "workspace folder")->required();
  cmd->add_option("--from", o->from,
                  "redo from this stage: priors, pairs, extract, match, map, "
                  "report")
      ->check(CLI::IsMember(RunStageNames()));
  cmd->add_option("--device", *device, "device index or name (GPU backends)");
  cmd->add_option("--max-images-without-priors", o->max_images_without_priors,
                  "without GNSS priors every pair is matched, up to this "
                  "many images")
      ->capture_default_str()
      ->check(CLI::Range(2, 100000));
  flags->Add(cmd, *o);
  AddTruthFlags(cmd, o->truth, o->truth_rig);
  cmd->callback([&run, o, flags] {
    run = [o, flags]() {
      flags->Apply(*o);
      PrintRunSummary(RunPipeline(*o));
      return 0;
    };
  });
}

void AddDemoCommand(CLI::App& app, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "demo",
      "synthesizes a small oblique 5-camera block and runs the whole pipeline "
      "on it");
  auto out = std::make_shared<std::string>("obsfm_demo");
  auto block = std::make_shared<SyntheticBlockOptions>();
  auto o = std::make_shared<RunOptions>();
  auto flags = std::make_shared<RunFlags>();
  cmd->add_option("--out", *out,
                  "output folder (block/: rendered images and truth, "
                  "workspace/: the run)")
      ->capture_default_str();
  AddBlockFlags(cmd, *block);
  flags->Add(cmd, *o);
  cmd->callback([&run, out, block, o, flags] {
    run = [out, block, o, flags]() {
      const fs::path root(*out);
      const fs::path block_dir = root / "block";
      SyntheticBlock b;
      if (const auto existing = ExistingSyntheticBlock(block_dir.string())) {
        b = *existing;
        fmt::print("using the block rendered before in {}\n",
                   block_dir.string());
        std::fflush(stdout);
      } else {
        block->num_threads = o->num_threads;
        const int n = block->strips * block->exposures_per_strip * 5;
        fmt::print(
            "rendering {} images ({} strips x {} exposures x 5 "
            "cameras, {} x {} px) into {}\n",
            n, block->strips, block->exposures_per_strip, block->image_width,
            block->image_height, block_dir.string());
        b = RenderSyntheticBlock(*block, block_dir.string());
        fmt::print("rendered in {} ({} buildings, {} GCPs)\n",
                   FormatDuration(b.time_s), b.num_buildings, b.num_gcps);
        std::fflush(stdout);
      }
      o->images = b.images;
      o->pos = b.pos;
      o->rig = b.rig;
      o->gcp = b.gcp;
      o->truth = b.truth;
      o->truth_rig = b.truth_rig;
      o->out = (root / "workspace").string();
      flags->Apply(*o);
      PrintRunSummary(RunPipeline(*o));
      return 0;
    };
  });
}

void AddEvalCommand(CLI::App& app, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "eval",
      "the paper's comparison of pair-selection methods on synthetic blocks");
  auto o = std::make_shared<EvalOptions>();
  o->out = "obsfm_eval";
  auto methods =
      std::make_shared<std::vector<std::string>>(std::vector<std::string>{
          "full-tcn", "reduced-tcn", "mst", "mst-expansion", "knn"});
  auto sweeps = std::make_shared<std::vector<std::string>>();
  auto backend = std::make_shared<std::string>("auto");
  cmd->add_option("--out", o->out,
                  "output folder (block/, runs/, eval.json, eval.html)")
      ->capture_default_str();
  cmd->add_option("--methods", *methods, "methods to compare")
      ->check(CLI::IsMember(kMethods))
      ->capture_default_str();
  cmd->add_option("--sweep", *sweeps,
                  "parameter sweeps with MST-Expansion: ro (R_o 0..0.8), rw "
                  "(R_w 0..1)")
      ->check(CLI::IsMember({"ro", "rw"}));
  cmd->add_option("--ro-values", o->ro_values, "R_o values of the sweep")
      ->capture_default_str();
  cmd->add_option("--rw-values", o->rw_values, "R_w values of the sweep")
      ->capture_default_str();
  AddBlockFlags(cmd, o->block);
  cmd->add_option("--backend", *backend, "compute backend")
      ->check(CLI::IsMember(kBackends))
      ->capture_default_str();
  cmd->add_option("--threads", o->num_threads, "worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--progress", o->progress,
                  "-1: bars on a terminal, lines otherwise; 0: none; 1: bars")
      ->capture_default_str()
      ->check(CLI::Range(-1, 1));
  cmd->callback([&run, o, methods, sweeps, backend] {
    run = [o, methods, sweeps, backend]() {
      o->methods.clear();
      for (const std::string& m : *methods) {
        o->methods.push_back(ParsePairMethod(m));
      }
      for (const std::string& s : *sweeps) {
        (s == "ro" ? o->sweep_overlap_ratio : o->sweep_weight_ratio) = true;
      }
      o->extraction.sift.backend = ParseBackend(*backend);
      o->matching.matching.backend = ParseBackend(*backend);
      const EvalSummary s = RunEvaluation(*o);
      fmt::print(
          "{} images, {} intersection tests, {} distinct pairs matched "
          "once in {}; matching time per method: the sum of its "
          "pairs' times\n",
          s.images, s.intersection_tests, s.union_pairs,
          FormatDuration(s.match_union_s));
      if (!s.methods.empty()) fmt::print("\n{}", EvalTable(s.methods));
      if (!s.sweep_ro.empty()) {
        fmt::print("\noverlap ratio R_o (MST-Expansion):\n{}",
                   EvalTable(s.sweep_ro));
      }
      if (!s.sweep_rw.empty()) {
        fmt::print("\nweight ratio R_w (MST-Expansion):\n{}",
                   EvalTable(s.sweep_rw));
      }
      fmt::print("\nwrote {} and {}\n", s.json_path, s.html_path);
      return 0;
    };
  });
}

void AddDevicesCommand(CLI::App& app, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "devices",
      "lists compute backends and devices found (Vulkan, OpenCL, "
      "CPU)");
  cmd->callback([&run] {
    run = []() {
      const ComputeInventory inv = ListComputeDevices();
      fmt::print("{:<8} {:>3}  {:<16} {:>9}  {}\n", "backend", "#", "type",
                 "memory", "device / driver");
      for (const ComputeDevice& d : inv.devices) {
        fmt::print(
            "{:<8} {:>3}  {:<16} {:>9}  {}\n{:<40}{}\n", BackendName(d.backend),
            d.index, d.type,
            d.memory_bytes ? fmt::format("{} MB", d.memory_bytes >> 20) : "-",
            d.name, "", d.driver);
      }
      for (const auto& [backend, why] : inv.unavailable) {
        fmt::print("{}: unavailable: {}\n", backend, why);
      }
      fmt::print("auto: {} ({})\n", BackendName(inv.auto_backend),
                 inv.auto_reason);
      return 0;
    };
  });
}

}  // namespace

void RegisterCommands(CLI::App& app, std::function<int()>& run) {
  AddPairsCommand(app, run);
  AddExtractCommand(app, run);
  AddMatchCommand(app, run);
  AddMapCommand(app, run);

  AddRunCommand(app, run);
  AddDemoCommand(app, run);
  AddEvalCommand(app, run);

  AddDevicesCommand(app, run);
}

}  // namespace obsfm
