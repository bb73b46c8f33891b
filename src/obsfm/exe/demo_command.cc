// obsfm demo
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "obsfm/exe/commands.h"
#include "obsfm/exe/flags.h"
#include "obsfm/pipeline/run_pipeline.h"
#include "obsfm/synthetic/synthetic_block.h"
#include "obsfm/util/progress.h"
#include "obsfm/util/timer.h"

namespace fs = std::filesystem;

namespace obsfm::cli {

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
      if (const auto existing =
              ExistingSyntheticBlock(block_dir.string(), block.get())) {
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

}  // namespace obsfm::cli
