// End to end on a block of low overlap: a rendered nadir block of three
// strips of five images at 45 % forward and 15 % side overlap (1000 x 750,
// f 684 px, strong distortion, a 45 ms rolling shutter, 80 m up), with GNSS
// and attitude in a POS file. Under a half forward overlap no point is seen
// by three images along a strip, so no image after the initial pair
// registers from 2D-3D correspondences: `run` must orient every image
// through the relative rotations and the GNSS priors (the global mapper,
// which takes over when the incremental one falls short) and say so.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "obsfm/util/text_file.h"
#include "test_command.h"

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace obsfm {
namespace {

constexpr int kImages = 15;

TEST(LowOverlapE2eTest, EveryImageOrientedThroughThePriors) {
  const fs::path root = fs::temp_directory_path() / "obsfm_low_overlap_e2e";
  fs::remove_all(root);
  const fs::path block = root / "block", ws = root / "run";
  const CommandResult render = RunCommand(fmt::format(
      "{} --out {} --nadir-only --width 1000 --height 750 --k1 -0.12 "
      "--k2 0.03 --strips 3 --exposures 5 --flight-height 80 "
      "--forward-overlap 0.45 --side-overlap 0.15 --readout-ms 45 "
      "--ground-speed 14 --turn-rate 4 --rig-distortion --gcps 0",
      OBSFM_RENDER_BLOCK, block.string()));
  ASSERT_EQ(render.code, 0) << render.out;
  const CommandResult run = RunCommand(fmt::format(
      "{} -v 0 run --progress 0 --images {} --pos {} --rig {} --truth {} "
      "--out {}",
      OBSFM_BINARY, (block / "images").string(), (block / "pos.csv").string(),
      (block / "rig.json").string(), (block / "truth.csv").string(),
      ws.string()));
  ASSERT_EQ(run.code, 0) << run.out;
  const Json summary =
      Json::parse(ReadFileBytes((ws / "summary.json").string()));
  EXPECT_EQ(summary["images_oriented"], kImages) << summary["unregistered"];
  EXPECT_EQ(summary["mapper_kind"], "global");
  bool said = false;
  for (const Json& w : summary["warnings"]) {
    said |= w.get<std::string>().find(
                "incremental mapper: its largest model "
                "holds") != std::string::npos;
  }
  EXPECT_TRUE(said) << summary["warnings"];
  // Every image by the view graph's rule, one entry each.
  EXPECT_EQ(summary["registration"]["rules"]["view graph"], kImages);
  EXPECT_EQ(summary["registration"]["images"].size(), size_t(kImages));
  // Held by 2 m GNSS priors and two-view points only: within a metre or so
  // (about 10 GSD) and a degree or two of the truth.
  EXPECT_LT(summary["gt"]["position_rmse_m"].get<double>(), 2.0);
  EXPECT_LT(summary["gt"]["rotation_rmse_deg"].get<double>(), 2.0);
  EXPECT_LT(summary["reprojection_rmse_px"].get<double>(), 0.5);
  fs::remove_all(root);
}

}  // namespace
}  // namespace obsfm
