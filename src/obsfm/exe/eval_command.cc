// obsfm eval
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "obsfm/eval/eval_pipeline.h"
#include "obsfm/exe/commands.h"
#include "obsfm/exe/flags.h"
#include "obsfm/util/timer.h"

namespace fs = std::filesystem;

namespace obsfm::cli {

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
  auto compute = std::make_shared<ComputeFlags>();
  cmd->add_option("--out", o->out,
                  "output folder (block/, runs/, eval.json, eval.html)")
      ->capture_default_str();
  cmd->add_option("--methods", *methods, "methods to compare")
      ->check(CLI::IsMember(PairMethodNames()))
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
  compute->Add(cmd);
  AddThreadsFlag(cmd, o->num_threads);
  cmd->add_option("--progress", o->progress,
                  "-1: bars on a terminal, lines otherwise; 0: none; 1: bars")
      ->capture_default_str()
      ->check(CheckedBy(&RunOptions::progress));
  cmd->callback([&run, o, methods, sweeps, compute] {
    run = [o, methods, sweeps, compute]() {
      o->methods.clear();
      for (const std::string& m : *methods) {
        o->methods.push_back(ParsePairMethod(m));
      }
      for (const std::string& s : *sweeps) {
        (s == "ro" ? o->sweep_overlap_ratio : o->sweep_weight_ratio) = true;
      }
      o->extraction.sift.compute = compute->Request();
      o->matching.matching.compute = compute->RequestFor("matching");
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

}  // namespace obsfm::cli
