// obsfm pairs
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "obsfm/exe/commands.h"
#include "obsfm/exe/flags.h"
#include "obsfm/pipeline/pairs_stage.h"
#include "obsfm/pipeline/priors_stage.h"
#include "obsfm/report/pair_figures.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"

namespace fs = std::filesystem;

namespace obsfm::cli {
namespace {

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
  AddMethodFlag(cmd, method);
  cmd->add_flag("--no-sdc", no_sdc,
                "intersection tests against every other image (the exhaustive "
                "test), to check SDC");
  cmd->add_option("--max-misses", o.intertest.max_consecutive_misses,
                  "SDC: consecutive non-intersections that stop a search (T_I)")
      ->capture_default_str()
      ->check(CheckedBy(&SrcInterTestOptions::max_consecutive_misses));
  cmd->add_option("--overlap-ratio", o.intertest.overlap_ratio,
                  "SOC overlap ratio (R_o)")
      ->capture_default_str()
      ->check(CheckedBy(&SrcInterTestOptions::overlap_ratio));
  cmd->add_option("--weight-ratio", o.graph.weight_ratio,
                  "edge weight: share of the overlap area (R_w)")
      ->capture_default_str()
      ->check(CheckedBy(&MatchGraphOptions::weight_ratio));
  cmd->add_option("--eigenvalue-ratio", o.graph.eigenvalue_ratio,
                  "MST-Expansion eigenvalue ratio (R_e)")
      ->capture_default_str()
      ->check(CheckedBy(&MatchGraphOptions::eigenvalue_ratio));
  cmd->add_option("--expansion-angle", o.graph.expansion_angle_deg,
                  "MST-Expansion region half-angle, degrees (alpha)")
      ->capture_default_str()
      ->check(CheckedBy(&MatchGraphOptions::expansion_angle_deg));
  cmd->add_option("--expansion-threshold", o.graph.expansion_threshold,
                  "MST-Expansion connections per region (T_e)")
      ->capture_default_str()
      ->check(CheckedBy(&MatchGraphOptions::expansion_threshold));
  cmd->add_flag("!--paper-graphs", o.keep_connected,
                "the paper's graphs exactly: no Full-TCN edges to join parts "
                "that SOC separates");
  cmd->add_option("--max-neighbors", o.intertest.max_neighbors,
                  "cap on neighbours one search visits")
      ->capture_default_str()
      ->check(CheckedBy(&SrcInterTestOptions::max_neighbors));
  cmd->add_option("--knn-neighbors", o.knn.max_num_neighbors,
                  "knn: nearest camera positions per image")
      ->capture_default_str()
      ->check(CheckedBy(&KnnPairOptions::max_num_neighbors));
  cmd->add_option("--knn-max-distance", o.knn.max_distance,
                  "knn: maximum distance, metres")
      ->capture_default_str()
      ->check(CheckedBy(&KnnPairOptions::max_distance));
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
    std::vector<std::string> sizes;
    for (const size_t size : s.components.sizes) {
      sizes.push_back(std::to_string(size));
    }
    fmt::print("components: {} (sizes {})\n", components, JoinFirst(sizes, 10));
  }
}

}  // namespace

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

}  // namespace obsfm::cli
