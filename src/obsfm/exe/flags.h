#pragma once

// Flag groups several subcommands share (priors, compute backend and device,
// features, threads, run, block, truth), each declared once.
#include <CLI/CLI.hpp>
#include <map>
#include <string>
#include <vector>

#include "obsfm/compute/backend.h"
#include "obsfm/feature/sift.h"
#include "obsfm/pipeline/priors_stage.h"
#include "obsfm/pipeline/run_pipeline.h"
#include "obsfm/synthetic/synthetic_block.h"

namespace obsfm::cli {

// Input paths checked with the reason the system gives (CLI11's
// ExistingDirectory says "does not exist" of a folder it may not enter).
extern const CLI::Validator kReadableFolder;
extern const CLI::Validator kReadableFile;
// A whole number >= 0, said in those words.
extern const CLI::Validator kNonNegativeInteger;

// A CLI check that runs the options' own Check() with the given value (the
// other fields at their defaults): a flag's range is the library's rule,
// written once, and its message names the flag.
template <typename Options, typename Field>
CLI::Validator CheckedBy(Field Options::*field) {
  return CLI::Validator(
      [field](std::string& text) -> std::string {
        Options options;
        Field value{};
        if (!CLI::detail::lexical_cast(text, value)) {
          return "not a valid value: " + text;
        }
        options.*field = value;
        try {
          options.Check();
        } catch (const std::exception& e) {
          return e.what();
        }
        return "";
      },
      "");
}

// --method: a pair selection method (PairMethodNames).
void AddMethodFlag(CLI::App* cmd, std::string& method);

// --threads (0 = all cores).
void AddThreadsFlag(CLI::App* cmd, int& threads);

// --max-image-size, --max-features, --sift-first-octave.
void AddFeatureFlags(CLI::App* cmd, SiftExtractionOptions& sift);

// --backend and --device: where SIFT and matching run (ComputeRegistry).
struct ComputeFlags {
  std::string backend = "auto";
  // One device, or a comma list: local rank k of an MPI run takes the k-th
  // (modulo its length), one GPU per rank.
  std::string device;
  int local_rank = 0;  // this process's on its node (cluster_role.h)

  void Add(CLI::App* cmd);
  ComputeRequest Request() const;
  // Request() for one stage of a multi-stage command: a GPU backend with
  // no implementation of `what` (an interface name of the registry) yet
  // leaves that stage to the CPU, said once, rather than failing the run.
  ComputeRequest RequestFor(const std::string& what) const;
};

// --colmap-camera-model: the COLMAP model of the database's cameras.
void AddColmapCameraModelFlag(CLI::App* cmd, std::string& model);
// --database-schema 3.8|4 (ExtractionOptions::database_schema).
void AddDatabaseSchemaFlag(CLI::App* cmd,
                           std::optional<DatabaseSchema>& schema);

// --max-image-megapixels: images declaring more pixels are refused from
// their header (ImageReadOptions::max_pixels).
void AddImageLimitFlag(CLI::App* cmd, ImageReadOptions& image);

// --pos, --rig, --images, --ground-elevation, --max-range-factor,
// --max-image-megapixels, --threads: the commands that read priors.
struct PriorFlags {
  std::string pos, rig, images;
  std::optional<double> ground_elevation;
  double max_range_factor = FootprintOptions().max_range_factor;
  ImageReadOptions image;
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
        ->check(CheckedBy(&FootprintOptions::max_range_factor));
    AddImageLimitFlag(cmd, image);
    AddThreadsFlag(cmd, threads);
  }

  PriorsInput ToInput() const {
    PriorsInput input;
    input.pos_path = pos;
    input.rig_path = rig;
    input.image_folder = images;
    input.options.ground_elevation = ground_elevation;
    input.options.footprint.max_range_factor = max_range_factor;
    input.options.num_threads = threads;
    input.options.image = image;
    return input;
  }
};

// Flags of `run` shared with `demo`, and what they set in RunOptions.
struct RunFlags {
  std::string method = "mst-expansion";
  ComputeFlags compute;
  bool no_sdc = false;

  void Add(CLI::App* cmd, RunOptions& o) {
    AddMethodFlag(cmd, method);
    compute.Add(cmd);
    AddFeatureFlags(cmd, o.extraction.sift);
    AddImageLimitFlag(cmd, o.priors.options.image);
    AddColmapCameraModelFlag(cmd, o.extraction.colmap_camera_model);
    AddDatabaseSchemaFlag(cmd, o.extraction.database_schema);
    AddThreadsFlag(cmd, o.num_threads);
    cmd->add_option("--progress", o.progress,
                    "-1: bars on a terminal, lines otherwise; 0: none; 1: bars")
        ->capture_default_str()
        ->check(CheckedBy(&RunOptions::progress));
    cmd->add_flag("--no-sdc", no_sdc,
                  "intersection tests against every other image");
  }

  void Apply(RunOptions& o) const {
    o.pairs.method = ParsePairMethod(method);
    o.pairs.intertest.use_sdc = !no_sdc;
    o.pairs.intertest.num_threads = o.num_threads;
    o.extraction.sift.compute = compute.Request();
    o.matching.matching.compute = compute.RequestFor("matching");
  }
};

// Creates the output folder; refuses a path that is a file, and a non-empty
// folder without an earlier obsfm output (pairs.json, summary.json,
// obsfm_run.json) in it, save the file `allowed` (map's --database).
void MakeOutputFolder(const std::string& out, const std::string& allowed = "");

// --mapper incremental|global (map, run).
void AddMapperKindFlag(CLI::App* cmd, MapStageOptions& map);
// --rolling-shutter auto|on|off.
void AddRollingShutterFlag(CLI::App* cmd, MapStageOptions& map);

// Self-calibration of the mapper (map, run): what is refined, the priors
// and the bounds that keep the intrinsics physical.
void AddSelfCalibrationFlags(CLI::App* cmd, IncrementalMapperOptions& m);

// The repair of weakly connected images (map, run): --no-repair and its
// thresholds.
void AddRepairFlags(CLI::App* cmd, RepairOptions& r);

// --truth, --truth-rig: ground truth of synthetic blocks (summary.json "gt").
void AddTruthFlags(CLI::App* cmd, std::string& truth, std::string& truth_rig);

// --strips, --exposures, --width, --height, --seed: a rendered block (demo,
// eval).
void AddBlockFlags(CLI::App* cmd, SyntheticBlockOptions& block);

// Warnings on stderr, one a line.
void PrintWarnings(const std::vector<std::string>& warnings);
// NoResultError (exit code 3) with the reason when the map has no model:
// the commonest of the images' (name: why), else the "no model: " warning.
void ThrowIfNoModel(size_t models,
                    const std::map<std::string, std::string>& unregistered,
                    const std::vector<std::string>& warnings);
void ThrowIfNoModel(const MapSummary& map);
// The run's warnings and brief report; NoResultError when it has no model.
void PrintRunSummary(const RunSummary& s);

}  // namespace obsfm::cli
