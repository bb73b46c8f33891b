// obsfm run
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "obsfm/exe/cluster_role.h"
#include "obsfm/exe/commands.h"
#include "obsfm/exe/flags.h"
#include "obsfm/pipeline/cluster_setup.h"
#include "obsfm/pipeline/run_pipeline.h"

namespace fs = std::filesystem;

namespace obsfm::cli {

void AddRunCommand(CLI::App& app, std::function<int()>& run,
                   ClusterSession* cluster) {
  auto* cmd = app.add_subcommand("run", "the whole pipeline, resumable");
  auto o = std::make_shared<RunOptions>();
  auto flags = std::make_shared<RunFlags>();
  cmd->add_option("--images", o->images, "image folder")
      ->required()
      ->check(kReadableFolder);
  cmd->add_option("--pos", o->pos, "POS file (CSV flight log)")
      ->check(kReadableFile);
  cmd->add_option("--rig", o->rig, "rig file (JSON cameras and mounts)")
      ->check(kReadableFile);
  cmd->add_option("--gcp", o->gcp, "ground control points (ODM gcp_list.txt)")
      ->check(kReadableFile);
  cmd->add_option("--out", o->out, "workspace folder")->required();
  cmd->add_option("--from", o->from,
                  "redo from this stage: priors, pairs, extract, match, map, "
                  "report")
      ->check(CLI::IsMember(RunStageNames()));
  cmd->add_option("--max-images-without-priors", o->max_images_without_priors,
                  "without GNSS priors every pair is matched, up to this "
                  "many images")
      ->capture_default_str()
      ->check(CheckedBy(&RunOptions::max_images_without_priors));
  flags->Add(cmd, *o);
  AddMapperKindFlag(cmd, o->map);
  AddRollingShutterFlag(cmd, o->map);
  AddSelfCalibrationFlags(cmd, o->map.mapper);
  AddRepairFlags(cmd, o->map.repair);
  AddTruthFlags(cmd, o->truth, o->truth_rig);
  cmd->callback([&run, o, flags, cluster] {
    run = [o, flags, cluster]() {
      flags->compute.local_rank = LocalRank(cluster);
      flags->Apply(*o);
      const ClusterRole role = TakeClusterRole(
          cluster, ClusterWorkerSetup(o->priors.options.image, o->extraction,
                                      o->matching, o->num_threads));
      if (role.served) return 0;
      o->extraction.workers = o->matching.workers = role.workers;
      PrintRunSummary(RunPipeline(*o));
      return 0;
    };
  });
}

}  // namespace obsfm::cli
