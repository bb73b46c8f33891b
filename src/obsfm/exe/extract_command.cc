// obsfm extract
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "obsfm/exe/cluster_role.h"
#include "obsfm/exe/commands.h"
#include "obsfm/exe/flags.h"
#include "obsfm/pipeline/cluster_setup.h"
#include "obsfm/pipeline/extract_stage.h"
#include "obsfm/util/string_util.h"

namespace fs = std::filesystem;

namespace obsfm::cli {

void AddExtractCommand(CLI::App& app, std::function<int()>& run,
                       ClusterSession* cluster) {
  auto* cmd = app.add_subcommand(
      "extract",
      "SIFT features into the database; cameras and prior positions from the "
      "rig/POS files (else EXIF)");
  auto flags = std::make_shared<PriorFlags>();
  auto database = std::make_shared<std::string>();
  auto compute = std::make_shared<ComputeFlags>();
  auto options = std::make_shared<ExtractionOptions>();
  flags->Add(cmd, /*images_required=*/true);
  cmd->add_option("--database", *database,
                  "SQLite database (COLMAP's schema, 3.8 or 4.x)")
      ->required();
  compute->Add(cmd);
  AddFeatureFlags(cmd, options->sift);
  AddColmapCameraModelFlag(cmd, options->colmap_camera_model);
  AddDatabaseSchemaFlag(cmd, options->database_schema);
  cmd->add_option("--sift-tile-size", options->sift.tile_size,
                  "octaves larger than this are processed in tiles of this "
                  "size (octave pixels; same features, bounded memory; 0 = "
                  "whole octaves as COLMAP)")
      ->capture_default_str()
      ->check(CheckedBy(&SiftExtractionOptions::tile_size));
  auto memory_mb = std::make_shared<size_t>(0);
  cmd->add_option("--max-memory-mb", *memory_mb,
                  "fewer images at once when their SIFT memory would pass this "
                  "(0 = half the physical memory)")
      ->capture_default_str()
      ->check(kNonNegativeInteger);  // -1 would wrap to 16 EB
  cmd->callback([&run, flags, database, compute, options, memory_mb, cluster] {
    run = [flags, database, compute, options, memory_mb, cluster]() {
      options->memory_budget_bytes = *memory_mb << 20;
      compute->local_rank = LocalRank(cluster);
      options->sift.compute = compute->Request();
      options->num_threads = flags->threads;
      PriorsInput input = flags->ToInput();
      // The workers match nothing here: the matching defaults.
      const MatchStageOptions no_matching;
      const ClusterRole role = TakeClusterRole(
          cluster, ClusterWorkerSetup(input.options.image, *options,
                                      no_matching, options->num_threads));
      if (role.served) return 0;
      options->workers = role.workers;
      const ExtractionSummary s = ExtractFeatures(input, *database, *options);
      fmt::print("images: {} ({} extracted now, {} already done, {} skipped)\n",
                 s.images_total, s.images_extracted, s.images_already_done,
                 s.skipped.size());
      for (const auto& [name, why] : s.skipped) {
        fmt::print("  skipped {}: {}\n", EchoText(name, 200), why);
      }
      fmt::print(
          "features: {} ({:.0f} per image), backend {}, priors {}\n",
          s.features,
          s.images_extracted ? double(s.features) / s.images_extracted : 0.0,
          s.backend,
          s.priors_written
              ? fmt::format("written for {} images", s.priors_written)
          : s.priors ? std::string("not written (the images were in the "
                                   "database already)")
          : s.no_priors_reason.empty() ? std::string("none")
                                       : "none (" + s.no_priors_reason + ")");
      std::string by_backend;
      for (const auto& [backend, images] : s.images_by_backend) {
        by_backend += fmt::format("{}{} {}", by_backend.empty() ? "" : ", ",
                                  backend, images);
      }
      if (!by_backend.empty())
        fmt::print("images by backend: {}\n", by_backend);
      for (const std::string& name : s.cpu_fallback) {
        fmt::print("  {}: the {} backend failed, features from the cpu path\n",
                   name, s.backend);
      }
      if (s.cluster.workers > 0) {
        fmt::print("cluster: {}\n",
                   DescribeTraffic(s.cluster, s.images_extracted, "image"));
      }
      fmt::print("time: {:.2f} s", s.time_s);
      if (s.images_extracted > 0 && s.time_s > 0) {
        fmt::print(" ({:.2f} s an image, {:.0f} images an hour)",
                   s.time_s / s.images_extracted,
                   3600.0 * s.images_extracted / s.time_s);
      }
      fmt::print("\n");
      return 0;
    };
  });
}

}  // namespace obsfm::cli
