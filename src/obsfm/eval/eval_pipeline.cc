#include "obsfm/eval/eval_pipeline.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>

#include "obsfm/io/database.h"
#include "obsfm/pipeline/priors_stage.h"
#include "obsfm/pipeline/stage_steps.h"
#include "obsfm/report/eval_report.h"
#include "obsfm/report/run_report.h"
#include "obsfm/util/error.h"
#include "obsfm/util/json_text.h"
#include "obsfm/util/progress.h"
#include "obsfm/util/text_file.h"
#include "obsfm/util/timer.h"

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace obsfm {
namespace {

struct Config {
  std::string label;
  PairSelectionOptions options;
  std::optional<double> parameter;
  std::vector<EvalRow>* rows = nullptr;
  PairSelection selection;
};

Json RowToJson(const EvalRow& r) {
  Json j;
  j["label"] = r.label;
  j["method"] = r.method;
  if (r.parameter) j["parameter"] = *r.parameter;
  j["images"] = r.images;
  j["pairs"] = r.pairs;
  j["pairs_verified"] = r.pairs_verified;
  j["match_time_s"] = r.match_s;
  j["images_oriented"] = r.oriented;
  j["models"] = r.models;
  j["points"] = r.points;
  j["reprojection_rmse_px"] = r.reprojection_rmse_px;
  if (r.ground_truth) {
    j["gt"] = {{"position_rmse_m", r.ground_truth->position_rmse},
               {"rotation_rmse_deg", r.ground_truth->rotation_rmse_deg}};
  }
  j["map_time_s"] = r.map_s;
  return j;
}

}  // namespace

void EvalOptions::Check() const {
  if (out.empty()) throw InputError("give --out (the evaluation folder)");
  if (methods.empty() && !sweep_overlap_ratio && !sweep_weight_ratio) {
    throw std::invalid_argument("nothing to evaluate: no method, no sweep");
  }
  for (double v : ro_values) {
    if (!(v >= 0 && v <= 1)) throw std::invalid_argument("R_o outside [0, 1]");
  }
  for (double v : rw_values) {
    if (!(v >= 0 && v <= 1)) throw std::invalid_argument("R_w outside [0, 1]");
  }
  block.Check();
  pairs.Check();
  matching.Check();
  map.Check();
}

EvalSummary RunEvaluation(const EvalOptions& options) {
  options.Check();
  const fs::path out(options.out);
  fs::create_directories(out);
  const ProgressDisplay display = ProgressDisplay::FromFlag(options.progress);
  const bool show = display.show;
  auto note = [&](const std::string& text) {
    if (show) fmt::print(stderr, "{}\n", text);
  };
  EvalSummary summary;

  // The block (rendered once; a rerun reuses it).
  const fs::path block_dir = out / "block";
  SyntheticBlock block;
  if (const auto existing = ExistingSyntheticBlock(block_dir.string())) {
    block = *existing;
    note("eval: using the block rendered before in " + block_dir.string());
  } else {
    SyntheticBlockOptions b = options.block;
    b.num_threads = options.num_threads;
    b.gcp_count = 0;  // the comparison is of relative orientation
    note(fmt::format("eval: rendering {} images into {}",
                     b.strips * b.exposures_per_strip * 5, block_dir.string()));
    block = RenderSyntheticBlock(b, block_dir.string());
  }
  PriorsInput priors;
  priors.pos_path = block.pos;
  priors.rig_path = block.rig;
  priors.image_folder = block.images;
  priors.options.num_threads = options.num_threads;
  const PriorBlock prior_block = LoadPriors(priors);
  summary.images = prior_block.images.size();
  const auto truth = ReadTruthFile(block.truth, block.truth_rig);

  // Every configuration's pairs.
  std::vector<Config> configs;
  for (const PairMethod m : options.methods) {
    Config c;
    c.label = PairMethodName(m);
    c.options = options.pairs;
    c.options.method = m;
    c.rows = &summary.methods;
    configs.push_back(c);
  }
  // A sweep: MST-Expansion with one parameter set to each value.
  auto sweep =
      [&](const std::vector<double>& values, const char* name,
          const std::function<void(PairSelectionOptions&, double)>& set,
          std::vector<EvalRow>* rows) {
        for (double v : values) {
          Config c;
          c.label = fmt::format("{}={:.1f}", name, v);
          c.options = options.pairs;
          c.options.method = PairMethod::kMstExpansion;
          set(c.options, v);
          c.parameter = v;
          c.rows = rows;
          configs.push_back(c);
        }
      };
  if (options.sweep_overlap_ratio) {
    sweep(
        options.ro_values, "R_o",
        [](PairSelectionOptions& o, double v) {
          o.intertest.overlap_ratio = v;
        },
        &summary.sweep_ro);
  }
  if (options.sweep_weight_ratio) {
    sweep(
        options.rw_values, "R_w",
        [](PairSelectionOptions& o, double v) { o.graph.weight_ratio = v; },
        &summary.sweep_rw);
  }
  std::set<std::pair<size_t, size_t>> union_pairs;
  for (Config& c : configs) {
    c.options.intertest.num_threads = options.num_threads;
    c.selection = SelectPairs(prior_block, c.options);
    union_pairs.insert(c.selection.pairs.begin(), c.selection.pairs.end());
    summary.intersection_tests = c.selection.intersection_tests;
  }
  summary.union_pairs = union_pairs.size();
  const std::vector<ImagePair> all(union_pairs.begin(), union_pairs.end());
  const fs::path pairs_txt = out / "pairs_union.txt";
  WriteFileAtomically(pairs_txt.string(), PairsToText(prior_block, all));

  // Features once, the union of the pairs once.
  const fs::path db_path = out / "database.db";
  summary.extract_s = ExtractStep(priors, db_path.string(), options.extraction,
                                  options.num_threads, display)
                          .time_s;
  // Per-pair times persist so that a resumed evaluation keeps them.
  const fs::path times_path = out / "pair_seconds.json";
  std::map<uint64_t, double> pair_seconds;
  if (fs::exists(times_path)) {
    // Kept in a variable: items() of a temporary would dangle.
    const Json stored = Json::parse(ReadFileBytes(times_path.string()));
    for (const auto& [k, v] : stored.items()) {
      pair_seconds[std::stoull(k)] = v.get<double>();
    }
  }
  {
    const MatchSummary ms =
        MatchStep(db_path.string(), pairs_txt.string(), options.matching,
                  options.num_threads, display);
    summary.match_union_s = ms.time_s;
    for (const auto& [id, s] : ms.pair_seconds) pair_seconds[id] = s;
    Json j = Json::object();
    for (const auto& [id, s] : pair_seconds) j[std::to_string(id)] = s;
    WriteFileAtomically(times_path.string(), JsonText(j, -1) + "\n");
  }
  std::map<std::string, int64_t> image_ids;
  for (const DbImage& image : Database::Open(db_path.string()).ReadImages()) {
    image_ids[image.name] = image.image_id;
  }

  // Each configuration: its pairs only, mapped and compared with the truth.
  for (size_t k = 0; k < configs.size(); ++k) {
    Config& c = configs[k];
    EvalRow row;
    row.label = c.label;
    row.method = PairMethodName(c.options.method);
    row.parameter = c.parameter;
    row.images = summary.images;
    row.pairs = c.selection.pairs.size();
    const fs::path run = out / "runs" / c.label;
    fs::create_directories(run / "pairs");
    WritePairSelection(prior_block, c.selection, c.options,
                       (run / "pairs").string());
    MapInput input;
    input.database_path = db_path.string();
    input.image_folder = block.images;
    input.out_folder = run.string();
    input.truth = truth;
    AddPriorsToMapInput(prior_block, options.map, &input);
    for (const ImagePair& p : c.selection.pairs) {
      const uint64_t id =
          Database::PairId(image_ids.at(prior_block.images[p.first].name),
                           image_ids.at(prior_block.images[p.second].name));
      input.only_pairs.insert(id);
      const auto t = pair_seconds.find(id);
      if (t != pair_seconds.end()) row.match_s += t->second;
    }
    Timer map_timer;
    const MapSummary ms = MapStep(
        input, options.map, options.num_threads, display,
        [&](const MapSummary& m) {
          const size_t oriented = m.models.empty() ? 0 : m.models[0].images;
          return fmt::format(
              "[{}/{}] {}: {} pairs, {}/{} oriented{}", k + 1, configs.size(),
              c.label, row.pairs, oriented, row.images,
              m.ground_truth ? fmt::format(", centres {:.3f} m",
                                           m.ground_truth->position_rmse)
                             : "");
        });
    row.map_s = map_timer.ElapsedSeconds();
    row.pairs_verified = ms.pairs_verified;
    row.models = ms.models.size();
    if (!ms.models.empty()) {
      row.oriented = ms.models[0].images;
      row.points = ms.models[0].points;
      row.reprojection_rmse_px = ms.models[0].reprojection_rmse_px;
    }
    row.ground_truth = ms.ground_truth;
    WriteRunReport(run.string(), (run / "report.html").string());
    c.rows->push_back(row);
  }

  summary.json_path = (out / "eval.json").string();
  WriteFileAtomically(summary.json_path, EvalToJson(summary));
  summary.html_path = (out / "eval.html").string();
  WriteEvalReport(summary.json_path, summary.html_path);
  return summary;
}

std::string EvalTable(const std::vector<EvalRow>& rows) {
  std::string t =
      fmt::format("{:<14} {:>7} {:>8} {:>9} {:>10} {:>8} {:>9} {:>10} {:>9}\n",
                  "method", "pairs", "verified", "match s", "oriented",
                  "points", "RMSE px", "centre m", "rot deg");
  for (const EvalRow& r : rows) {
    t += fmt::format(
        "{:<14} {:>7} {:>8} {:>9.1f} {:>10} {:>8} {:>9.3f} {:>10} {:>9}\n",
        r.label, r.pairs, r.pairs_verified, r.match_s,
        fmt::format("{}/{}", r.oriented, r.images), r.points,
        r.reprojection_rmse_px,
        r.ground_truth ? fmt::format("{:.3f}", r.ground_truth->position_rmse)
                       : "-",
        r.ground_truth
            ? fmt::format("{:.4f}", r.ground_truth->rotation_rmse_deg)
            : "-");
  }
  return t;
}

std::string EvalToJson(const EvalSummary& s) {
  Json j;
  j["images"] = s.images;
  j["intersection_tests"] = s.intersection_tests;
  j["union_pairs"] = s.union_pairs;
  j["extract_time_s"] = s.extract_s;
  j["match_union_time_s"] = s.match_union_s;
  for (const auto& [key, rows] :
       {std::pair<const char*, const std::vector<EvalRow>*>{"methods",
                                                            &s.methods},
        {"sweep_overlap_ratio", &s.sweep_ro},
        {"sweep_weight_ratio", &s.sweep_rw}}) {
    Json a = Json::array();
    for (const EvalRow& r : *rows) a.push_back(RowToJson(r));
    j[key] = a;
  }
  return JsonText(j) + "\n";
}

}  // namespace obsfm
