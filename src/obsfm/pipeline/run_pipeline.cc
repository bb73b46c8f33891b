#include "obsfm/pipeline/run_pipeline.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "obsfm/io/database.h"
#include "obsfm/report/run_report.h"
#include "obsfm/util/error.h"
#include "obsfm/util/progress.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"
#include "obsfm/util/timer.h"

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace obsfm {
namespace {

constexpr char kManifest[] = "obsfm_run.json";

enum Stage { kPriors, kPairs, kExtract, kMatch, kMap, kReport, kNumStages };

// FNV-1a of a file's bytes, as hex; "" for no file.
std::string FileFingerprint(const std::string& path) {
  if (path.empty()) return "";
  return fmt::format("{:016x}", Fnv1a64(ReadFileBytes(path)));
}

std::string Absolute(const std::string& path) {
  if (path.empty()) return "";
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  return ec ? fs::absolute(path).string() : p.string();
}

// Files under a folder, relative names, sorted.
std::vector<std::string> ListFiles(const std::string& folder) {
  std::vector<std::string> names;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(folder, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it->is_regular_file()) {
      names.push_back(fs::relative(it->path(), folder).string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string FirstFew(const std::vector<std::string>& names, size_t count = 5) {
  std::string s;
  for (size_t i = 0; i < std::min(count, names.size()); ++i) {
    s += (i ? ", " : "") + names[i];
  }
  if (names.size() > count) s += fmt::format(", ... ({} in all)", names.size());
  return s;
}

// obsfm_run.json: the inputs a workspace was made from and the stages done.
class Manifest {
 public:
  explicit Manifest(fs::path folder) : path_(folder / kManifest) {}

  bool Exists() const { return fs::exists(path_); }
  void Load() {
    try {
      json_ = Json::parse(ReadFileBytes(path_.string()));
    } catch (const std::exception& e) {
      throw InputError(
          path_.string(), 0,
          std::string("not a valid workspace record: ") + e.what());
    }
  }
  void Save() const {
    WriteFileAtomically(path_.string(), json_.dump(2) + "\n");
  }
  const std::string path() const { return path_.string(); }

  std::string Input(const std::string& key) const {
    const auto it = json_.find("inputs");
    if (it == json_.end() || !it->contains(key)) return "";
    return (*it)[key].get<std::string>();
  }
  void SetInput(const std::string& key, const std::string& value) {
    json_["inputs"][key] = value;
  }
  bool HasInputs() const { return json_.contains("inputs"); }
  bool Done(Stage s) const {
    const auto it = json_.find("stages");
    if (it == json_.end()) return false;
    const auto st = it->find(RunStageNames()[s]);
    return st != it->end() && st->value("done", false);
  }
  double TimeOf(Stage s) const {
    const auto it = json_.find("stages");
    if (it == json_.end()) return 0;
    const auto st = it->find(RunStageNames()[s]);
    return st != it->end() ? st->value("time_s", 0.0) : 0.0;
  }
  void SetDone(Stage s, bool done, double time_s = 0) {
    json_["stages"][RunStageNames()[s]] = {{"done", done}, {"time_s", time_s}};
    Save();
  }

 private:
  fs::path path_;
  Json json_ = Json::object();
};

// Lowers info logging to warnings while progress bars show the same.
class QuietInfoLogs {
 public:
  explicit QuietInfoLogs(bool quiet) : level_(spdlog::get_level()) {
    if (quiet && level_ == spdlog::level::info) {
      spdlog::set_level(spdlog::level::warn);
    }
  }
  ~QuietInfoLogs() { spdlog::set_level(level_); }

 private:
  spdlog::level::level_enum level_;
};

void RemoveIfExists(const fs::path& path, const std::string& why) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return;
  spdlog::warn("run: {}: removing {}", why, path.string());
  fs::remove_all(path, ec);
  if (ec) {
    throw std::runtime_error("cannot remove " + path.string() + ": " +
                             ec.message());
  }
}

std::string ExhaustivePairsJson(size_t images, size_t pairs, double time_s) {
  Json j;
  j["images"] = images;
  j["intersection_tests"] = 0;
  j["method"] = "exhaustive";
  j["pairs"] = pairs;
  j["by_method"] = {
      {"full_tcn", 0}, {"reduced_tcn", 0}, {"mst", 0}, {"mst_expansion", 0}};
  j["components"] = images > 0 ? 1 : 0;
  j["time_s"] = time_s;
  j["priors"] = false;
  return j.dump(2) + "\n";
}

}  // namespace

const std::vector<std::string>& RunStageNames() {
  static const std::vector<std::string> names = {"priors", "pairs", "extract",
                                                 "match",  "map",   "report"};
  return names;
}

void RunOptions::Check() const {
  if (images.empty()) throw InputError("give --images (the image folder)");
  if (out.empty()) throw InputError("give --out (the workspace folder)");
  if (!from.empty()) {
    const auto& names = RunStageNames();
    if (std::find(names.begin(), names.end(), from) == names.end()) {
      throw std::invalid_argument(
          fmt::format("--from: unknown stage \"{}\" (priors, pairs, extract, "
                      "match, map, report)",
                      from));
    }
  }
  if (max_images_without_priors < 2) {
    throw std::invalid_argument("max_images_without_priors must be >= 2");
  }
  pairs.Check();
  matching.Check();
  map.Check();
}

RunSummary RunPipeline(const RunOptions& options) {
  options.Check();
  RunSummary summary;
  summary.out = options.out;
  const fs::path out(options.out);
  std::error_code ec;
  if (!fs::is_directory(options.images, ec)) {
    throw InputError(options.images, 0, "is not a readable folder");
  }
  const std::vector<std::string> files = ListFiles(options.images);
  if (files.empty()) {
    throw InputError(options.images, 0, "the image folder is empty");
  }
  summary.images_in_folder = files.size();

  // The workspace: new, or made from the same inputs.
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) {
    throw InputError(options.out, 0, "exists and is not a folder");
  }
  Manifest manifest(out);
  int redo = kNumStages;  // first stage to redo
  if (!options.from.empty()) {
    redo = static_cast<int>(std::find(RunStageNames().begin(),
                                      RunStageNames().end(), options.from) -
                            RunStageNames().begin());
  }
  const std::map<std::string, std::string> inputs = {
      {"images", Absolute(options.images)},
      {"pos", FileFingerprint(options.pos)},
      {"rig", FileFingerprint(options.rig)}};
  const std::map<std::string, std::string> map_inputs = {
      {"gcp", FileFingerprint(options.gcp)},
      {"truth", FileFingerprint(options.truth)}};
  if (manifest.Exists()) {
    manifest.Load();
    std::vector<std::string> changed;
    for (const auto& [key, value] : inputs) {
      if (manifest.Input(key) != value) changed.push_back(key);
    }
    if (!changed.empty() && redo > kExtract) {
      std::string what;
      for (const auto& key : changed) what += (what.empty() ? "" : ", ") + key;
      throw InputError(
          manifest.path(), 0,
          fmt::format("this workspace was made from other inputs ({} differ; "
                      "images were {}); give a new --out, or --from priors to "
                      "redo it with these",
                      what, manifest.Input("images")));
    }
    for (const auto& [key, value] : map_inputs) {
      if (manifest.Input(key) != value && redo > kMap) {
        spdlog::warn("run: the {} file changed: redoing from map", key);
        redo = kMap;
      }
    }
    const std::string method = manifest.Input("method");
    const std::string wanted = PairMethodName(options.pairs.method);
    if (!method.empty() && method != wanted && redo > kPairs) {
      spdlog::warn("run: pair method {} -> {}: redoing from pairs", method,
                   wanted);
      redo = kPairs;
    }
  } else if (fs::exists(out, ec) && !fs::is_empty(out, ec)) {
    throw InputError(options.out, 0,
                     fmt::format("exists, is not empty and is not an obsfm "
                                 "workspace (no {}); give a new or empty --out",
                                 kManifest));
  }
  fs::create_directories(out, ec);
  if (ec) {
    throw InputError(options.out, 0, "cannot create folder: " + ec.message());
  }
  for (const auto& [key, value] : inputs) manifest.SetInput(key, value);
  for (const auto& [key, value] : map_inputs) manifest.SetInput(key, value);
  manifest.Save();

  const fs::path db_path = out / "database.db";
  const fs::path pairs_txt = out / "pairs" / "pairs.txt";
  // Undo what a redo replaces (each removal is logged).
  if (redo < kNumStages) {
    const std::string why = "redo from " + RunStageNames()[redo];
    if (redo <= kExtract) RemoveIfExists(db_path, why);
    if (redo <= kPairs) RemoveIfExists(out / "pairs", why);
    if (redo == kMatch && fs::exists(db_path)) {
      spdlog::warn("run: {}: removing the matches of {}", why,
                   db_path.string());
      Database::Open(db_path.string()).DeleteAllMatches();
    }
    if (redo <= kMap) {
      RemoveIfExists(out / "sparse", why);
      RemoveIfExists(out / "georeferenced", why);
      RemoveIfExists(out / "summary.json", why);
    }
    for (int s = redo; s < kNumStages; ++s) {
      manifest.SetDone(static_cast<Stage>(s), false);
    }
  }

  const bool show = options.progress != 0;
  const int interactive = options.progress < 0 ? -1 : options.progress;
  QuietInfoLogs quiet(show);
  auto note = [&](const std::string& stage, const std::string& text) {
    if (show) fmt::print(stderr, "{:<8} {}\n", stage, text);
  };
  Timer total;
  auto finish = [&](Stage s, double seconds) {
    summary.timings_s.push_back({RunStageNames()[s], seconds});
    manifest.SetDone(s, true, seconds);
  };
  auto skipped = [&](Stage s) {
    summary.skipped_stages.push_back(RunStageNames()[s]);
    summary.timings_s.push_back({RunStageNames()[s], manifest.TimeOf(s)});
    note(RunStageNames()[s], "done before, skipped");
  };

  // 1. Priors (always read: later stages need them; cheap).
  Timer t1;
  PriorsInput priors_input = options.priors;
  priors_input.pos_path = options.pos;
  priors_input.rig_path = options.rig;
  priors_input.image_folder = options.images;
  priors_input.options.num_threads = options.num_threads;
  priors_input.options.skip_missing_images = true;
  std::optional<PriorBlock> block;
  std::vector<std::string> image_names;
  if (options.pos.empty()) {
    const ExifBlock exif = ReadExifBlock(
        options.images, {options.num_threads, /*require_gps=*/false});
    if (exif.has_gps) {
      block = PriorsFromExif(exif, priors_input);
    } else {
      summary.priors = false;
      for (const PosRecord& r : exif.pos.records)
        image_names.push_back(r.image);
      summary.warnings.push_back(fmt::format(
          "{}: not every image has GPS and no POS file was given: no priors, "
          "every pair is matched",
          options.images));
      spdlog::warn("run: {}", summary.warnings.back());
    }
  } else {
    block = LoadPriors(priors_input);
  }
  if (block) {
    for (const ImagePrior& image : block->images) {
      image_names.push_back(image.name);
    }
    for (const auto& [line, name] : block->missing_images) {
      summary.warnings.push_back(
          fmt::format("{}:{}: image \"{}\" is not in the image folder; "
                      "skipped",
                      options.pos, line, name));
    }
    std::set<std::string> used(image_names.begin(), image_names.end());
    std::vector<std::string> unused;
    for (const std::string& f : files) {
      if (!used.count(f)) unused.push_back(f);
    }
    if (!unused.empty()) {
      summary.warnings.push_back(fmt::format(
          "{} file{} in {} not in the {} and not used: {}", unused.size(),
          unused.size() == 1 ? "" : "s", options.images,
          options.pos.empty() ? "readable images" : "POS file " + options.pos,
          FirstFew(unused)));
      spdlog::warn("run: {}", summary.warnings.back());
    }
  }
  summary.images_used = image_names.size();
  finish(kPriors, t1.ElapsedSeconds());
  note("priors", fmt::format("{} images{}, {:.2f} s", image_names.size(),
                             summary.priors ? "" : " (no GNSS priors)",
                             t1.ElapsedSeconds()));

  // 2. Pairs.
  Timer t2;
  summary.method = summary.priors ? PairMethodName(options.pairs.method)
                                  : std::string("exhaustive");
  if (manifest.Done(kPairs) && fs::exists(pairs_txt)) {
    skipped(kPairs);
  } else {
    std::vector<std::pair<std::string, std::string>> named;
    fs::create_directories(out / "pairs");
    if (block) {
      const PairSelection selection = SelectPairs(*block, options.pairs);
      WritePairSelection(*block, selection, options.pairs,
                         (out / "pairs").string());
      for (const ImagePair& p : selection.pairs) {
        named.push_back(
            {block->images[p.first].name, block->images[p.second].name});
      }
    } else {
      if (image_names.size() >
          static_cast<size_t>(options.max_images_without_priors)) {
        throw InputError(
            options.images, 0,
            fmt::format("{} images without GNSS priors: matching every pair "
                        "is limited to {} images; give a POS file (--pos) or "
                        "GPS-tagged images",
                        image_names.size(), options.max_images_without_priors));
      }
      std::string text;
      for (size_t i = 0; i < image_names.size(); ++i) {
        for (size_t j = i + 1; j < image_names.size(); ++j) {
          named.push_back({image_names[i], image_names[j]});
          text += image_names[i] + " " + image_names[j] + "\n";
        }
      }
      WriteFileAtomically(pairs_txt.string(), text);
      WriteFileAtomically((out / "pairs" / "pairs.json").string(),
                          ExhaustivePairsJson(image_names.size(), named.size(),
                                              t2.ElapsedSeconds()));
    }
    // Matches of pairs no longer selected leave the database.
    if (fs::exists(db_path)) {
      Database db = Database::Open(db_path.string());
      std::map<std::string, int64_t> ids;
      for (const DbImage& image : db.ReadImages())
        ids[image.name] = image.image_id;
      std::set<uint64_t> keep;
      for (const auto& [a, b] : named) {
        const auto ia = ids.find(a), ib = ids.find(b);
        if (ia != ids.end() && ib != ids.end()) {
          keep.insert(Database::PairId(ia->second, ib->second));
        }
      }
      const size_t removed = db.DeletePairsNotIn(keep);
      if (removed > 0) {
        spdlog::warn("run: {} matched pairs are no longer selected: removed",
                     removed);
      }
    }
    manifest.SetInput("method", summary.method);
    manifest.Save();
    finish(kPairs, t2.ElapsedSeconds());
    note("pairs", fmt::format("{} pairs ({}), {:.2f} s", named.size(),
                              summary.method, t2.ElapsedSeconds()));
  }
  summary.pairs_selected = TextFile::Read(pairs_txt.string()).lines.size();

  // 3. Features.
  if (manifest.Done(kExtract) && fs::exists(db_path)) {
    skipped(kExtract);
  } else {
    ProgressBar bar("extract", "images", stderr, show ? interactive : 0);
    ExtractionOptions extraction = options.extraction;
    extraction.num_threads = options.num_threads;
    if (show) extraction.progress = bar.Callback();
    PriorsInput input = priors_input;
    if (!block) input.pos_path.clear();
    summary.extraction = ExtractFeatures(input, db_path.string(), extraction);
    const ExtractionSummary& e = summary.extraction;
    for (const auto& [name, why] : e.skipped) {
      summary.warnings.push_back(
          fmt::format("{}/{}: {}; skipped", options.images, name, why));
    }
    if (show) {
      bar.Finish(fmt::format(
          "{} features{}", e.features,
          e.images_already_done
              ? fmt::format(", {} images done before", e.images_already_done)
              : ""));
    }
    finish(kExtract, e.time_s);
  }

  // 4. Matching and geometric verification.
  if (manifest.Done(kMatch)) {
    skipped(kMatch);
  } else {
    ProgressBar bar("match", "pairs", stderr, show ? interactive : 0);
    MatchStageOptions matching = options.matching;
    matching.num_threads = options.num_threads;
    if (show) matching.progress = bar.Callback();
    summary.matching =
        MatchPairs(db_path.string(), pairs_txt.string(), matching);
    if (show) {
      bar.Finish(fmt::format("{} verified", summary.matching.pairs_verified));
    }
    finish(kMatch, summary.matching.time_s);
  }

  // 5. Mapping, georeferencing, export.
  const fs::path summary_json = out / "summary.json";
  if (manifest.Done(kMap) && fs::exists(summary_json)) {
    skipped(kMap);
  } else {
    Timer t5;
    ProgressBar bar("map", "images", stderr, show ? interactive : 0);
    MapInput input;
    input.database_path = db_path.string();
    input.image_folder = options.images;
    input.out_folder = options.out;
    input.gcp_path = options.gcp;
    if (block) {
      AddPriorsToMapInput(*block, options.map, &input);
      for (const auto& [line, name] : block->missing_images) {
        input.dropped_images.insert(name);
      }
    }
    for (const auto& [name, why] : summary.extraction.skipped) {
      input.dropped_images.insert(name);
    }
    if (!options.truth.empty()) {
      input.truth = ReadTruthFile(options.truth, options.truth_rig.empty()
                                                     ? options.rig
                                                     : options.truth_rig);
    }
    MapStageOptions map = options.map;
    map.num_threads = options.num_threads;
    if (show) map.mapper.progress = bar.Callback();
    summary.map = MapDatabase(input, map);
    summary.map_ran = true;
    for (const std::string& w : summary.map.warnings) {
      summary.warnings.push_back(w);
    }
    if (show) {
      const size_t oriented =
          summary.map.models.empty() ? 0 : summary.map.models[0].images;
      bar.Finish(
          fmt::format("{} of {} oriented", oriented, summary.map.images_total));
    }
    finish(kMap, t5.ElapsedSeconds());
  }

  // summary.json: the run's stage times (the map's own steps kept apart).
  {
    Json j = Json::parse(ReadFileBytes(summary_json.string()));
    if (!j.contains("map_timings_s")) j["map_timings_s"] = j["timings_s"];
    Json timings = Json::object();
    for (int s = kPriors; s <= kMap; ++s) {
      timings[RunStageNames()[s]] = manifest.TimeOf(static_cast<Stage>(s));
    }
    j["timings_s"] = timings;
    j["pairs_selected"] = summary.pairs_selected;
    j["method"] = summary.method;
    j["backend"] = summary.matching.backend.empty()
                       ? j.value("backend", std::string("cpu"))
                       : summary.matching.backend;
    WriteFileAtomically(summary_json.string(), j.dump(2) + "\n");
  }

  // 6. Report.
  Timer t6;
  summary.report_path = (out / "report.html").string();
  WriteRunReport(options.out, summary.report_path);
  finish(kReport, t6.ElapsedSeconds());
  note("report", summary.report_path);
  summary.timings_s.push_back({"total", total.ElapsedSeconds()});
  return summary;
}

std::string RunBriefReport(const RunSummary& s) {
  const Json j =
      Json::parse(ReadFileBytes((fs::path(s.out) / "summary.json").string()));
  std::string r;
  r += fmt::format("images: {} of {} oriented", j.value("images_oriented", 0),
                   j.value("images_total", 0));
  if (j.contains("models") && j["models"].size() > 1) {
    r += fmt::format(" (largest of {} models)", j["models"].size());
  }
  r += "\n";
  r += fmt::format(
      "points: {}, observations {}, mean track length {:.2f}, reprojection "
      "RMSE {:.3f} px\n",
      j.value("points", 0), j.value("observations", 0),
      j.value("mean_track_length", 0.0), j.value("reprojection_rmse_px", 0.0));
  r += fmt::format(
      "pairs: {} selected ({}), {} verified\n", j.value("pairs_selected", 0),
      j.value("method", std::string("?")), j.value("pairs_verified", 0));
  if (j.contains("gnss")) {
    r +=
        fmt::format("georeferenced: {} GNSS priors, similarity RMSE {:.2f} m\n",
                    j["gnss"].value("inliers", 0),
                    j["gnss"].value("similarity_rmse_m", 0.0));
  }
  if (j.contains("gcp")) {
    const auto& c = j["gcp"]["control_rmse_m"];
    const auto& k = j["gcp"]["check_rmse_m"];
    r += fmt::format(
        "GCP RMSE: control X {:.3f} Y {:.3f} Z {:.3f} m, check X {:.3f} Y "
        "{:.3f} Z {:.3f} m\n",
        c[0].get<double>(), c[1].get<double>(), c[2].get<double>(),
        k[0].get<double>(), k[1].get<double>(), k[2].get<double>());
  }
  if (j.contains("gt")) {
    r += fmt::format(
        "ground truth: camera centres {:.3f} m RMSE (max {:.3f} m), rotations "
        "{:.4f} deg RMSE, after a similarity\n",
        j["gt"].value("position_rmse_m", 0.0),
        j["gt"].value("position_max_m", 0.0),
        j["gt"].value("rotation_rmse_deg", 0.0));
  }
  std::string times;
  for (const auto& [stage, seconds] : s.timings_s) {
    times += fmt::format("{}{} {}", times.empty() ? "" : ", ", stage,
                         FormatDuration(seconds));
  }
  r += "time: " + times + "\n";
  if (!s.skipped_stages.empty()) {
    std::string list;
    for (const auto& st : s.skipped_stages)
      list += (list.empty() ? "" : ", ") + st;
    r += "done before (skipped): " + list + "\n";
  }
  if (!s.report_path.empty()) r += "report: " + s.report_path + "\n";
  return r;
}

}  // namespace obsfm
