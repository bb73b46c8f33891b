// obsfm match
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "obsfm/exe/cluster_role.h"
#include "obsfm/exe/commands.h"
#include "obsfm/exe/flags.h"
#include "obsfm/pipeline/cluster_setup.h"
#include "obsfm/pipeline/match_stage.h"
#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"

namespace fs = std::filesystem;

namespace obsfm::cli {

void AddMatchCommand(CLI::App& app, std::function<int()>& run,
                     ClusterSession* cluster) {
  auto* cmd = app.add_subcommand(
      "match",
      "descriptor matching + geometric verification of the listed pairs");
  auto database = std::make_shared<std::string>();
  auto pairs = std::make_shared<std::string>();
  auto compute = std::make_shared<ComputeFlags>();
  auto options = std::make_shared<MatchStageOptions>();
  cmd->add_option("--database", *database,
                  "SQLite database (COLMAP's schema, 3.8 or 4.x)")
      ->required()
      ->check(kReadableFile);
  cmd->add_option("--pairs", *pairs, "pair list, \"name1 name2\" a line")
      ->required()
      ->check(kReadableFile);
  compute->Add(cmd);
  cmd->add_option("--max-ratio", options->matching.max_ratio, "Lowe's ratio")
      ->capture_default_str()
      ->check(CheckedBy(&MatchingOptions::max_ratio));
  cmd->add_option("--max-distance", options->matching.max_distance,
                  "descriptor distance, radians")
      ->capture_default_str()
      ->check(CheckedBy(&MatchingOptions::max_distance));
  cmd->add_option(
         "--flann-min-features", options->matching.flann_min_features,
         "approximate FLANN kd-trees (COLMAP 3.8) instead of every exact "
         "product when both images have this many features (0 = "
         "always exact)")
      ->capture_default_str()
      ->check(CheckedBy(&MatchingOptions::flann_min_features));
  cmd->add_flag(
      "--no-watermark-test",
      [options](int64_t) {
        options->pair.verification.detect_watermark = false;
      },
      "do not mark pairs matched only by a border translation as WATERMARK");
  cmd->add_option("--max-error", options->pair.verification.max_error,
                  "RANSAC threshold, pixels")
      ->capture_default_str()
      ->check(CheckedBy(&VerificationOptions::max_error));
  cmd->add_option("--min-inliers", options->pair.verification.min_num_inliers,
                  "verified pairs need this many inliers")
      ->capture_default_str()
      ->check(CheckedBy(&VerificationOptions::min_num_inliers));
  cmd->add_flag("--guided", options->pair.guided_by_priors,
                "only candidates near the epipolar lines of the prior poses");
  cmd->add_option("--guided-max-angle", options->pair.guided_max_angle_deg,
                  "half-width of the epipolar band, degrees")
      ->capture_default_str()
      ->check(CheckedBy(&PairMatchingOptions::guided_max_angle_deg));
  AddThreadsFlag(cmd, options->num_threads);
  cmd->callback([&run, database, pairs, compute, options, cluster] {
    run = [database, pairs, compute, options, cluster]() {
      compute->local_rank = LocalRank(cluster);
      options->matching.compute = compute->Request();
      // The workers extract nothing here: the extraction defaults.
      const ExtractionOptions no_extraction;
      const ClusterRole role = TakeClusterRole(
          cluster, ClusterWorkerSetup(ImageReadOptions(), no_extraction,
                                      *options, options->num_threads));
      if (role.served) return 0;
      options->workers = role.workers;
      const MatchSummary s = MatchPairs(*database, *pairs, *options);
      if (s.pairs_total == 0) {
        throw InputError(*pairs, 0,
                         "holds no pairs (\"name1 name2\" a line, as "
                         "COLMAP's pair lists)");
      }
      fmt::print("pairs: {} ({} matched now, {} already done), {} verified{}\n",
                 s.pairs_total, s.pairs_matched, s.pairs_already_done,
                 s.pairs_verified,
                 options->pair.guided_by_priors
                     ? fmt::format(", {} guided by prior poses", s.pairs_guided)
                     : std::string());
      fmt::print(
          "matches: {} raw, {} inliers ({:.0f} per verified pair), backend "
          "{}\n",
          s.matches, s.inliers,
          s.pairs_verified ? double(s.inliers) / s.pairs_verified : 0.0,
          s.backend);
      if (s.pairs_left_out > 0) {
        fmt::print("left out: {} pairs of images skipped at extraction\n",
                   s.pairs_left_out);
        for (const auto& [name, why] : s.skipped_images) {
          fmt::print("  {}: {}\n", EchoText(name, 200), EchoText(why, 300));
        }
      }
      if (s.cluster.workers > 0) {
        fmt::print("cluster: {}\n",
                   DescribeTraffic(s.cluster, s.pairs_matched, "pair"));
      }
      if (s.pairs_matched > 0 && s.cluster.workers == 0) {
        const double n = static_cast<double>(s.pairs_matched);
        fmt::print(
            "per pair: {:.4f} s matching, {:.4f} s verification, {:.4f} s "
            "reading features, {:.4f} s writing (thread-seconds)\n",
            s.matching_s / n, s.verification_s / n, s.reading_s / n,
            s.writing_s / n);
      }
      fmt::print("time: {:.2f} s", s.time_s);
      if (s.pairs_matched > 0 && s.time_s > 0) {
        fmt::print(" ({:.1f} pairs a second)", s.pairs_matched / s.time_s);
      }
      fmt::print("\n");
      return 0;
    };
  });
}

}  // namespace obsfm::cli
