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

namespace {

// One evaluation in its folder: the block, every configuration's pairs,
// the features and the union of the pairs matched once, then each
// configuration mapped from its own pairs.
class Evaluation {
 public:
  explicit Evaluation(const EvalOptions& options)
      : options_(options),
        out_(options.out),
        display_(ProgressDisplay::FromFlag(options.progress)) {}

  EvalSummary Run() {
    fs::create_directories(out_);
    block_ = BlockOnce();
    priors_.pos_path = block_.pos;
    priors_.rig_path = block_.rig;
    priors_.image_folder = block_.images;
    priors_.options.num_threads = options_.num_threads;
    prior_block_ = LoadPriors(priors_);
    summary_.images = prior_block_.images.size();
    truth_ = ReadTruthFile(block_.truth, block_.truth_rig);
    AddConfigurations();
    const fs::path pairs_txt = SelectEveryConfigurationsPairs();
    MatchUnionOnce(pairs_txt);
    for (size_t k = 0; k < configs_.size(); ++k) {
      configs_[k].rows->push_back(MapConfiguration(k));
    }
    summary_.json_path = (out_ / "eval.json").string();
    WriteFileAtomically(summary_.json_path, EvalToJson(summary_));
    summary_.html_path = (out_ / "eval.html").string();
    WriteEvalReport(summary_.json_path, summary_.html_path);
    return summary_;
  }

 private:
  void Note(const std::string& text) const {
    if (display_.show) fmt::print(stderr, "{}\n", text);
  }

  // The block, rendered once: a rerun reuses it.
  SyntheticBlock BlockOnce() const {
    const fs::path block_dir = out_ / "block";
    if (const auto existing = ExistingSyntheticBlock(block_dir.string())) {
      Note("eval: using the block rendered before in " + block_dir.string());
      return *existing;
    }
    SyntheticBlockOptions b = options_.block;
    b.num_threads = options_.num_threads;
    b.gcp_count = 0;  // the comparison is of relative orientation
    Note(fmt::format("eval: rendering {} images into {}",
                     b.strips * b.exposures_per_strip * 5, block_dir.string()));
    return RenderSyntheticBlock(b, block_dir.string());
  }

  // The methods, then each sweep: MST-Expansion with one parameter set to
  // each value.
  void AddConfigurations() {
    for (const PairMethod m : options_.methods) {
      Config c;
      c.label = PairMethodName(m);
      c.options = options_.pairs;
      c.options.method = m;
      c.rows = &summary_.methods;
      configs_.push_back(c);
    }
    if (options_.sweep_overlap_ratio) {
      Sweep(
          options_.ro_values, "R_o",
          [](PairSelectionOptions& o, double v) {
            o.intertest.overlap_ratio = v;
          },
          &summary_.sweep_ro);
    }
    if (options_.sweep_weight_ratio) {
      Sweep(
          options_.rw_values, "R_w",
          [](PairSelectionOptions& o, double v) { o.graph.weight_ratio = v; },
          &summary_.sweep_rw);
    }
  }

  void Sweep(const std::vector<double>& values, const char* name,
             const std::function<void(PairSelectionOptions&, double)>& set,
             std::vector<EvalRow>* rows) {
    for (double v : values) {
      Config c;
      c.label = fmt::format("{}={:.1f}", name, v);
      c.options = options_.pairs;
      c.options.method = PairMethod::kMstExpansion;
      set(c.options, v);
      c.parameter = v;
      c.rows = rows;
      configs_.push_back(c);
    }
  }

  // Each configuration's pairs; their union goes to pairs_union.txt, whose
  // path is returned.
  fs::path SelectEveryConfigurationsPairs() {
    std::set<std::pair<size_t, size_t>> union_pairs;
    for (Config& c : configs_) {
      c.options.intertest.num_threads = options_.num_threads;
      c.selection = SelectPairs(prior_block_, c.options);
      union_pairs.insert(c.selection.pairs.begin(), c.selection.pairs.end());
      summary_.intersection_tests = c.selection.intersection_tests;
    }
    summary_.union_pairs = union_pairs.size();
    const std::vector<ImagePair> all(union_pairs.begin(), union_pairs.end());
    const fs::path pairs_txt = out_ / "pairs_union.txt";
    WriteFileAtomically(pairs_txt.string(), PairsToText(prior_block_, all));
    return pairs_txt;
  }

  // Features once, the union of the pairs once; each pair's matching time
  // persists in pair_seconds.json, so a resumed evaluation keeps it.
  void MatchUnionOnce(const fs::path& pairs_txt) {
    db_path_ = (out_ / "database.db").string();
    summary_.extract_s = ExtractStep(priors_, db_path_, options_.extraction,
                                     options_.num_threads, display_)
                             .time_s;
    const fs::path times_path = out_ / "pair_seconds.json";
    if (fs::exists(times_path)) {
      // Kept in a variable: items() of a temporary would dangle.
      const Json stored = Json::parse(ReadFileBytes(times_path.string()));
      for (const auto& [k, v] : stored.items()) {
        pair_seconds_[std::stoull(k)] = v.get<double>();
      }
    }
    const MatchSummary ms =
        MatchStep(db_path_, pairs_txt.string(), options_.matching,
                  options_.num_threads, display_);
    summary_.match_union_s = ms.time_s;
    for (const auto& [id, seconds] : ms.pair_seconds) {
      pair_seconds_[id] = seconds;
    }
    Json j = Json::object();
    for (const auto& [id, seconds] : pair_seconds_) {
      j[std::to_string(id)] = seconds;
    }
    WriteFileAtomically(times_path.string(), JsonText(j, -1) + "\n");
    for (const DbImage& image : Database::Open(db_path_).ReadImages()) {
      image_ids_[image.name] = image.image_id;
    }
  }

  // The map input of configuration c: its pairs only, with the truth; adds
  // its pairs' matching time to the row.
  MapInput MapInputOf(const Config& c, const fs::path& run, EvalRow* row) {
    MapInput input;
    input.database_path = db_path_;
    input.image_folder = block_.images;
    input.out_folder = run.string();
    input.truth = truth_;
    AddPriorsToMapInput(prior_block_, options_.map, &input);
    for (const ImagePair& p : c.selection.pairs) {
      const uint64_t id =
          Database::PairId(image_ids_.at(prior_block_.images[p.first].name),
                           image_ids_.at(prior_block_.images[p.second].name));
      input.only_pairs.insert(id);
      const auto t = pair_seconds_.find(id);
      if (t != pair_seconds_.end()) row->match_s += t->second;
    }
    return input;
  }

  // Configuration k mapped in runs/LABEL and compared with the truth.
  EvalRow MapConfiguration(size_t k) {
    const Config& c = configs_[k];
    EvalRow row;
    row.label = c.label;
    row.method = PairMethodName(c.options.method);
    row.parameter = c.parameter;
    row.images = summary_.images;
    row.pairs = c.selection.pairs.size();
    const fs::path run = out_ / "runs" / c.label;
    fs::create_directories(run / "pairs");
    WritePairSelection(prior_block_, c.selection, c.options,
                       (run / "pairs").string());
    const MapInput input = MapInputOf(c, run, &row);
    Timer map_timer;
    const MapSummary ms = MapStep(
        input, options_.map, options_.num_threads, display_,
        [&](const MapSummary& m) {
          const size_t oriented = m.models.empty() ? 0 : m.models[0].images;
          return fmt::format(
              "[{}/{}] {}: {} pairs, {}/{} oriented{}", k + 1, configs_.size(),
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
    return row;
  }

  const EvalOptions& options_;
  const fs::path out_;
  const ProgressDisplay display_;
  EvalSummary summary_;
  SyntheticBlock block_;
  PriorsInput priors_;
  PriorBlock prior_block_;
  std::map<std::string, PoseSample> truth_;
  std::vector<Config> configs_;
  std::string db_path_;
  std::map<uint64_t, double> pair_seconds_;
  std::map<std::string, int64_t> image_ids_;
};

}  // namespace

EvalSummary RunEvaluation(const EvalOptions& options) {
  options.Check();
  return Evaluation(options).Run();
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
