#include "obsfm/pipeline/run_pipeline.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>

#include "obsfm/io/database.h"
#include "obsfm/pipeline/stage_steps.h"
#include "obsfm/pipeline/workspace.h"
#include "obsfm/report/brief_report.h"
#include "obsfm/report/run_report.h"
#include "obsfm/util/error.h"
#include "obsfm/util/json_text.h"
#include "obsfm/util/logging.h"
#include "obsfm/util/progress.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"
#include "obsfm/util/timer.h"

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace obsfm {
namespace {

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

// The image folder's files by name, size and modification time: another
// set of images, or one replaced, changes it (hashing every byte of a
// block would cost a minute a rerun).
std::string FolderFingerprint(const std::string& folder,
                              const std::vector<std::string>& names) {
  uint64_t h = Fnv1a64("");
  for (const std::string& name : names) {
    std::error_code ec;
    const fs::path path = fs::path(folder) / name;
    const auto size = fs::file_size(path, ec);
    const auto time = fs::last_write_time(path, ec).time_since_epoch().count();
    h = Fnv1a64(fmt::format("{}\n{}\n{}\n", name, size, time), h);
  }
  return fmt::format("{:016x}", h);
}

std::string FirstFew(const std::vector<std::string>& names, size_t count = 5) {
  std::string s = JoinFirst(names, count);
  if (names.size() > count) s += fmt::format(" ({} in all)", names.size());
  return s;
}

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
  return JsonText(j) + "\n";
}

// One stage of the table: whether the outputs an earlier run recorded as
// done are still there (false: always run), what redoing it removes, and
// the work (seconds).
struct RunStage {
  std::string name;
  std::function<bool()> outputs_present;
  std::function<void(const std::string& why)> invalidate;
  std::function<double()> run;
};

// Where a rerun starts over: `from` (kNumStages: nowhere) and whether the
// features and matches are kept (a changed pair method: extraction and
// matching resume, the pairs stage drops the matches no longer selected).
struct Redo {
  size_t from = 0;
  bool keep_features = false;
};

// One `obsfm run`: the stage table over a workspace.
class PipelineRun {
 public:
  // The image folder is listed before the workspace is made: a folder that
  // cannot be read leaves nothing behind.
  explicit PipelineRun(const RunOptions& options)
      : o_(options),
        files_(ImageFolderFiles(options.images, options.out)),
        ws_(Workspace::Open(options.out)),
        display_(ProgressDisplay::FromFlag(options.progress)) {
    KeepStreamedInputs();
  }

  RunSummary Run();

 private:
  enum StageIndex { kPriors, kPairs, kExtract, kMatch, kMap, kReport };

  std::vector<RunStage> Stages();
  Redo CheckInputs(size_t num_stages);
  double Priors();
  void RequireReadouts(const Rig& rig) const;
  double Pairs();
  double Extract();
  double Match();
  double Map();
  void WriteRepairedPairs(const RepairSummary& repair) const;
  double Report();
  void WriteRunTimings() const;
  void Note(const std::string& stage, const std::string& text) const {
    if (display_.show) fmt::print(stderr, "{:<8} {}\n", stage, text);
  }

  static std::vector<std::string> ImageFolderFiles(const std::string& folder,
                                                   const std::string& out);

  void KeepStreamedInputs();

  RunOptions o_;
  std::vector<std::string> files_;  // in the image folder
  Workspace ws_;
  ProgressDisplay display_;
  RunSummary summary_;
  // Inputs to record once a stage has run on them (CheckInputs).
  std::map<std::string, std::string> pending_inputs_;
  PriorsInput priors_input_;
  std::optional<PriorBlock> block_;  // none without GNSS priors
  std::vector<std::string> image_names_;
};

std::vector<RunStage> PipelineRun::Stages() {
  const auto never = [] { return false; };
  const auto always = [] { return true; };
  const auto nothing = [](const std::string&) {};
  const std::vector<std::string>& name = RunStageNames();
  return {
      {name[kPriors], never, nothing, [this] { return Priors(); }},
      {name[kPairs], [this] { return fs::exists(ws_.pairs_list()); },
       [this](const std::string& why) { ws_.Remove(ws_.pairs_folder(), why); },
       [this] { return Pairs(); }},
      {name[kExtract], [this] { return fs::exists(ws_.database()); },
       [this](const std::string& why) { ws_.Remove(ws_.database(), why); },
       [this] { return Extract(); }},
      {name[kMatch], always,
       [this](const std::string& why) {
         if (!fs::exists(ws_.database())) return;
         spdlog::warn("run: {}: removing the matches of {}", why,
                      ws_.database().string());
         Database::Open(ws_.database().string()).DeleteAllMatches();
       },
       [this] { return Match(); }},
      {name[kMap], [this] { return fs::exists(ws_.summary_json()); },
       [this](const std::string& why) {
         ws_.Remove(ws_.folder() / "sparse", why);
         ws_.Remove(ws_.folder() / "georeferenced", why);
         ws_.Remove(ws_.summary_json(), why);
       },
       [this] { return Map(); }},
      {name[kReport], never, nothing, [this] { return Report(); }},
  };
}

// The mapper's self-calibration settings as one line: other settings redo
// the map stage of a finished workspace.
std::string SelfCalibrationSettings(const IncrementalMapperOptions& m) {
  const BundleAdjustmentOptions& ba = m.ba;
  const SelfCalibrationOptions& c = m.calibration;
  return fmt::format(
      "focal {} pp {} radial {} k3 {} tangential {} focal_sigma {} "
      "distortion_sigma {} max_focal_change {} max_focal_change_rejected {} "
      "min_images {} min_observations {} min_view_spread {} two_view {}",
      ba.refine_focal, ba.refine_principal_point, ba.refine_radial,
      ba.refine_k3, ba.refine_tangential, ba.focal_prior_sigma,
      ba.distortion_prior_sigma_px, c.max_focal_change,
      c.max_focal_change_rejected, c.min_images, c.min_observations,
      c.min_focal_view_spread_deg, !m.ignore_two_view_tracks);
}

// The repair's settings as one line (others redo the map stage).
std::string RepairSettings(const RepairOptions& r) {
  if (!r.enabled) return "off";
  return fmt::format(
      "min_pairs {} min_multiview {} failed {} per_image {} max {} rounds {}",
      r.min_verified_pairs, r.min_multiview_features, r.weak_on_failed_pair,
      r.pairs_per_weak_image, r.max_pairs_per_image, r.max_rounds);
}

// The inputs against the workspace's record: other images, POS or rig is
// an error (unless everything from extract on is redone); another GCP or
// truth file, other self-calibration or repair settings or another mapper
// redo from map, another pair
// method from pairs.
Redo PipelineRun::CheckInputs(size_t num_stages) {
  Redo redo{num_stages, false};
  if (!o_.from.empty()) {
    const auto& names = RunStageNames();
    redo.from = std::find(names.begin(), names.end(), o_.from) - names.begin();
  }
  const std::map<std::string, std::string> inputs = {
      {"images", Absolute(o_.images)},
      {"image_files", FolderFingerprint(o_.images, files_)},
      {"pos", FileFingerprint(o_.pos)},
      {"rig", FileFingerprint(o_.rig)}};
  const std::map<std::string, std::string> map_inputs = {
      {"gcp", FileFingerprint(o_.gcp)},
      {"truth", FileFingerprint(o_.truth)},
      {"self-calibration", SelfCalibrationSettings(o_.map.mapper)},
      {"repair", RepairSettings(o_.map.repair)},
      // Empty for the incremental mapper: workspaces from before the
      // global one read as incremental.
      {"mapper", o_.map.mapper_kind == MapStageOptions::MapperKind::kGlobal
                     ? "global"
                     : ""}};
  const std::map<std::string, std::string> stage_inputs = {
      {"features", ExtractionSettings(o_.extraction, o_.priors.options.image)},
      {"matching", MatchingSettings(o_.matching)}};
  if (ws_.HasInputs()) {
    const std::vector<std::string> changed = ws_.ChangedInputs(inputs);
    if (!changed.empty() && redo.from > kExtract) {
      throw InputError(
          ws_.record_path(), 0,
          fmt::format("this workspace was made from other inputs ({} differ; "
                      "images were {}); give a new --out, or --from priors to "
                      "redo it with these",
                      Join(changed, ", "), ws_.Input("images")));
    }
    // Other inputs invalidate everything made from them: the pairs too,
    // even with --from extract.
    if (!changed.empty() && redo.from > kPairs) {
      spdlog::warn("run: {} changed: redoing from pairs", Join(changed, ", "));
      redo = {kPairs, false};
    }
    for (const std::string& key : ws_.ChangedInputs(map_inputs)) {
      if (redo.from > kMap) {
        const bool file = key == "gcp" || key == "truth";
        spdlog::warn("run: the {} {} changed: redoing from map", key,
                     file ? "file" : "settings");
        redo.from = kMap;
      }
    }
    // Other feature or matching settings redo the stage they change (a
    // workspace that recorded none keeps its own).
    for (const auto& [key, stage] :
         {std::pair{"features", kExtract}, std::pair{"matching", kMatch}}) {
      const std::string recorded = ws_.Input(key);
      if (!recorded.empty() && recorded != stage_inputs.at(key) &&
          redo.from > static_cast<size_t>(stage)) {
        spdlog::warn("run: the {} settings changed: redoing from {}", key,
                     RunStageNames()[stage]);
        redo = {static_cast<size_t>(stage), false};
      }
    }
    // The method asked for (a block without priors records "exhaustive" as
    // the method used).
    const std::string requested = ws_.Input("method_requested");
    const std::string method =
        requested.empty() ? ws_.Input("method") : requested;
    const std::string wanted = PairMethodName(o_.pairs.method);
    if (!method.empty() && method != wanted && redo.from > kPairs) {
      spdlog::warn("run: pair method {} -> {}: redoing from pairs", method,
                   wanted);
      redo = {kPairs, /*keep_features=*/true};
    }
  }
  // Recorded once the priors stage has read and checked them: a run that
  // fails on a bad input leaves no record of it, and fixing the input and
  // running again is not refused as "other inputs".
  pending_inputs_ = inputs;
  pending_inputs_.insert(map_inputs.begin(), map_inputs.end());
  pending_inputs_.insert(stage_inputs.begin(), stage_inputs.end());
  return redo;
}

// The image folder's files, less the workspace's own when it lies inside
// (its database and report are no images, and would change the folder's
// listing on every rerun).
std::vector<std::string> PipelineRun::ImageFolderFiles(
    const std::string& folder, const std::string& out) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw InputError(folder, 0, "is not a readable folder");
  }
  std::vector<std::string> files = ListFilesUnder(folder);
  const fs::path inside = fs::weakly_canonical(out, ec).lexically_relative(
      fs::weakly_canonical(folder, ec));
  if (!ec && inside == ".") {
    throw InputError(out, 0, "is the image folder: give the workspace its own");
  }
  if (!ec && !inside.empty() && *inside.begin() != "..") {
    const std::string prefix = inside.string() + "/";
    std::erase_if(
        files, [&](const std::string& f) { return f.rfind(prefix, 0) == 0; });
  }
  if (files.empty()) throw InputError(folder, 0, "the image folder is empty");
  return files;
}

// An input given as a pipe (`--pos <(...)`) can be read once, and the run
// reads its inputs more than once (to fingerprint them, then to use them):
// such an input is read once into the workspace, and that copy used.
void PipelineRun::KeepStreamedInputs() {
  for (auto [flag, path] : {std::pair{"pos", &o_.pos},
                            {"rig", &o_.rig},
                            {"gcp", &o_.gcp},
                            {"truth", &o_.truth},
                            {"truth-rig", &o_.truth_rig}}) {
    std::error_code ec;
    if (path->empty() || fs::is_regular_file(*path, ec)) continue;
    const fs::path copy = ws_.folder() / "inputs" / flag;
    fs::create_directories(copy.parent_path());
    WriteFileAtomically(copy.string(), ReadFileBytes(*path));
    spdlog::info("run: --{} {} is no regular file: read once into {}", flag,
                 *path, copy.string());
    *path = copy.string();
  }
}

RunSummary PipelineRun::Run() {
  summary_.out = o_.out;
  summary_.images_in_folder = files_.size();

  const std::vector<RunStage> stages = Stages();
  const Redo redo = CheckInputs(stages.size());
  // Undo what a redo replaces (each removal is logged).
  for (size_t s = redo.from; s < stages.size(); ++s) {
    const bool kept = redo.keep_features && (s == kExtract || s == kMatch);
    if (!kept) stages[s].invalidate("redo from " + stages[redo.from].name);
    ws_.SetDone(stages[s].name, false);
  }

  QuietInfoLogs quiet(display_.show);
  Timer total;
  for (const RunStage& stage : stages) {
    if (ws_.Done(stage.name) && stage.outputs_present()) {
      summary_.skipped_stages.push_back(stage.name);
      summary_.timings_s.push_back({stage.name, ws_.TimeOf(stage.name)});
      Note(stage.name, "done before, skipped");
      continue;
    }
    const double seconds = stage.run();
    if (!pending_inputs_.empty()) {
      ws_.SetInputs(pending_inputs_);
      pending_inputs_.clear();
    }
    summary_.timings_s.push_back({stage.name, seconds});
    ws_.SetDone(stage.name, true, seconds);
  }
  summary_.timings_s.push_back({"total", total.ElapsedSeconds()});
  return summary_;
}

// 1. Priors (always read: later stages need them; cheap).
double PipelineRun::Priors() {
  Timer timer;
  priors_input_ = o_.priors;
  priors_input_.pos_path = o_.pos;
  priors_input_.rig_path = o_.rig;
  priors_input_.image_folder = o_.images;
  priors_input_.options.num_threads = o_.num_threads;
  priors_input_.options.skip_missing_images = true;
  std::set<std::string> said_unreadable;  // not listed again as unused
  if (o_.pos.empty()) {
    const ExifBlock exif = ReadExifBlock(
        o_.images,
        {o_.num_threads, /*require_gps=*/false, o_.priors.options.image});
    for (const auto& [path, why] : exif.unreadable) {
      said_unreadable.insert(fs::path(path).filename().string());
    }
    if (exif.has_gps) {
      block_ = PriorsFromExif(exif, priors_input_);
    } else {
      summary_.priors = false;
      for (const PosRecord& r : exif.pos.records)
        image_names_.push_back(r.image);
      summary_.warnings.push_back(fmt::format(
          "{}: {} and no POS file was given: no priors, every pair is "
          "matched",
          o_.images, exif.no_gps_reason));
      spdlog::info("run: {}", summary_.warnings.back());
    }
  } else {
    block_ = LoadPriors(priors_input_);
  }
  if (block_) {
    for (const ImagePrior& image : block_->images) {
      image_names_.push_back(image.name);
    }
    for (const auto& [line, name] : block_->missing_images) {
      summary_.warnings.push_back(
          fmt::format("{}:{}: image \"{}\" is not in the image folder; "
                      "skipped",
                      o_.pos, line, name));
    }
    for (const std::string& far : block_->far_images) {
      summary_.warnings.push_back(far);
    }
    std::set<std::string> used(image_names_.begin(), image_names_.end());
    std::vector<std::string> unused;
    for (const std::string& f : files_) {
      if (!used.count(f) && !said_unreadable.count(f)) {
        unused.push_back(EchoText(f, 200));
      }
    }
    if (!unused.empty()) {
      summary_.warnings.push_back(
          fmt::format("{} file{} in {} not in the {} and not used: {}",
                      unused.size(), unused.size() == 1 ? "" : "s", o_.images,
                      o_.pos.empty() ? "readable images" : "POS file " + o_.pos,
                      FirstFew(unused)));
      spdlog::info("run: {}", summary_.warnings.back());
    }
  }
  if (block_) RequireReadouts(block_->rig);
  summary_.images_used = image_names_.size();
  Note("priors", fmt::format("{} images{}, {:.2f} s", image_names_.size(),
                             summary_.priors ? "" : " (no GNSS priors)",
                             timer.ElapsedSeconds()));
  return timer.ElapsedSeconds();
}

// With --rolling-shutter on, a camera without a readout time is refused
// here, before anything is extracted (the map stage would refuse it after
// extraction and matching).
void PipelineRun::RequireReadouts(const Rig& rig) const {
  if (o_.map.rolling_shutter != MapStageOptions::RollingShutterMode::kOn) {
    return;
  }
  std::set<int> used;
  for (const ImagePrior& image : block_->images) used.insert(image.camera);
  for (const int camera : used) {
    if (rig.cameras[camera].readout_s > 0) continue;
    throw InputError(
        o_.rig.empty() ? o_.images : o_.rig, 0,
        fmt::format("--rolling-shutter on: camera \"{}\" has no readout "
                    "time; give readout_ms in the rig file, or use "
                    "--rolling-shutter auto",
                    EchoText(rig.cameras[camera].id, 80)));
  }
}

// 2. Pairs: the selection method's pairs, or every pair without priors.
double PipelineRun::Pairs() {
  Timer timer;
  summary_.method = summary_.priors ? PairMethodName(o_.pairs.method)
                                    : std::string("exhaustive");
  std::vector<std::pair<std::string, std::string>> named;
  fs::create_directories(ws_.pairs_folder());
  if (block_) {
    const PairSelection selection = SelectPairs(*block_, o_.pairs);
    WritePairSelection(*block_, selection, o_.pairs,
                       ws_.pairs_folder().string());
    for (const ImagePair& p : selection.pairs) {
      named.push_back(
          {block_->images[p.first].name, block_->images[p.second].name});
    }
  } else {
    if (image_names_.size() >
        static_cast<size_t>(o_.max_images_without_priors)) {
      throw InputError(
          o_.images, 0,
          fmt::format("{} images without GNSS priors: matching every pair "
                      "is limited to {} images; give a POS file (--pos) or "
                      "GPS-tagged images",
                      image_names_.size(), o_.max_images_without_priors));
    }
    std::string text;
    for (size_t i = 0; i < image_names_.size(); ++i) {
      for (size_t j = i + 1; j < image_names_.size(); ++j) {
        named.push_back({image_names_[i], image_names_[j]});
        text += image_names_[i] + " " + image_names_[j] + "\n";
      }
    }
    WriteFileAtomically(ws_.pairs_list().string(), text);
    WriteFileAtomically((ws_.pairs_folder() / "pairs.json").string(),
                        ExhaustivePairsJson(image_names_.size(), named.size(),
                                            timer.ElapsedSeconds()));
  }
  // Matches of pairs no longer selected leave the database.
  if (fs::exists(ws_.database())) {
    Database db = Database::Open(ws_.database().string());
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
  ws_.SetInput("method", summary_.method);
  ws_.SetInput("method_requested", PairMethodName(o_.pairs.method));
  Note("pairs", fmt::format("{} pairs ({}), {:.2f} s", named.size(),
                            summary_.method, timer.ElapsedSeconds()));
  return timer.ElapsedSeconds();
}

// 3. Features.
double PipelineRun::Extract() {
  PriorsInput input = priors_input_;
  if (!block_) input.pos_path.clear();
  summary_.extraction = ExtractStep(
      input, ws_.database().string(), o_.extraction, o_.num_threads, display_,
      [](const ExtractionSummary& e) {
        return fmt::format(
            "{} features{}", e.features,
            e.images_already_done
                ? fmt::format(", {} images done before", e.images_already_done)
                : "");
      });
  for (const auto& [name, why] : summary_.extraction.skipped) {
    summary_.warnings.push_back(
        SkippedImageMessage((fs::path(o_.images) / name).string(), why));
  }
  return summary_.extraction.time_s;
}

// 4. Matching and geometric verification.
double PipelineRun::Match() {
  summary_.matching =
      MatchStep(ws_.database().string(), ws_.pairs_list().string(), o_.matching,
                o_.num_threads, display_, [](const MatchSummary& m) {
                  return fmt::format("{} verified", m.pairs_verified);
                });
  return summary_.matching.time_s;
}

// 5. Mapping, georeferencing, export.
double PipelineRun::Map() {
  Timer timer;
  MapInput input;
  input.database_path = ws_.database().string();
  input.image_folder = o_.images;
  input.out_folder = o_.out;
  input.gcp_path = o_.gcp;
  MapStageOptions map = o_.map;
  map.repair.matching = o_.matching;
  if (block_) {
    AddPriorsToMapInput(*block_, o_.map, &input);
    // The selected pairs; the repair adds to them, and without it pairs an
    // earlier repair added are not used.
    const Database db = Database::Open(ws_.database().string());
    for (const auto& [a, b] : ReadPairList(ws_.pairs_list().string(), db)) {
      input.selected_pairs.insert(Database::PairId(a, b));
    }
    if (map.repair.enabled) {
      input.repair_candidates = RepairCandidates(*block_, o_.pairs);
    } else {
      input.only_pairs = input.selected_pairs;
    }
    for (const auto& [line, name] : block_->missing_images) {
      input.dropped_images.insert(name);
    }
  }
  for (const auto& [name, why] : summary_.extraction.skipped) {
    input.dropped_images.insert(name);
  }
  if (!o_.truth.empty()) {
    input.truth =
        ReadTruthFile(o_.truth, o_.truth_rig.empty() ? o_.rig : o_.truth_rig);
  }
  summary_.map =
      MapStep(input, map, o_.num_threads, display_, [](const MapSummary& m) {
        const size_t oriented = m.models.empty() ? 0 : m.models[0].images;
        return fmt::format("{} of {} oriented{}", oriented, m.images_total,
                           m.repair.ran ? fmt::format(", {} pairs repaired",
                                                      m.repair.pairs.size())
                                        : "");
      });
  summary_.map_ran = true;
  if (block_) WriteRepairedPairs(summary_.map.repair);
  for (const std::string& w : summary_.map.warnings) {
    summary_.warnings.push_back(w);
  }
  return timer.ElapsedSeconds();
}

// pairs/repaired.txt (COLMAP pair list) and pairs.json `pairs_repaired`,
// `pairs_matched`: the selection plus what the repair added.
void PipelineRun::WriteRepairedPairs(const RepairSummary& repair) const {
  std::string text;
  for (const RepairedPair& p : repair.pairs) {
    text += p.name1 + " " + p.name2 + "\n";
  }
  WriteFileAtomically((ws_.pairs_folder() / "repaired.txt").string(), text);
  const std::string path = (ws_.pairs_folder() / "pairs.json").string();
  Json j = Json::parse(ReadFileBytes(path));
  j["pairs_repaired"] = repair.pairs.size();
  j["pairs_matched"] = j.value("pairs", size_t{0}) + repair.pairs.size();
  j["repair"] = {{"enabled", o_.map.repair.enabled},
                 {"weak_images", repair.weak_images.size()},
                 {"still_weak", repair.still_weak},
                 {"max_pairs_per_image", o_.map.repair.max_pairs_per_image},
                 {"list", "repaired.txt"}};
  WriteFileAtomically(path, JsonText(j) + "\n");
}

// summary.json: the run's stage times (the map's own steps kept apart).
void PipelineRun::WriteRunTimings() const {
  const std::string path = ws_.summary_json().string();
  Json j = Json::parse(ReadFileBytes(path));
  if (!j.contains("map_timings_s")) j["map_timings_s"] = j["timings_s"];
  Json timings = Json::object();
  for (int s = kPriors; s <= kMap; ++s) {
    timings[RunStageNames()[s]] = ws_.TimeOf(RunStageNames()[s]);
  }
  j["timings_s"] = timings;
  j["pairs_selected"] = summary_.pairs_selected;
  // A skipped pairs stage leaves the method to the workspace record.
  j["method"] = summary_.method.empty() ? ws_.Input("method") : summary_.method;
  // Images by the backend of their features, and those a GPU backend left
  // to the CPU path, over the whole block: the database records each
  // image's, so a resumed run reports what an uninterrupted one does.
  Json by_backend = Json::object(), fallback = Json::array();
  const std::map<std::string, std::string> backends =
      fs::exists(ws_.database())
          ? Database::Open(ws_.database().string()).ReadImageBackends()
          : std::map<std::string, std::string>();
  for (const auto& [name, backend] : backends) {
    const bool cpu_fallback = backend == "cpu fallback";
    const std::string key = cpu_fallback ? "cpu" : backend;
    by_backend[key] = by_backend.value(key, 0) + 1;
    if (cpu_fallback) fallback.push_back(name);
  }
  if (!by_backend.empty()) {
    j["features_backend"] = by_backend;
    j["features_cpu_fallback"] = fallback;
  }
  // A distributed run's traffic, by the stages that ran on workers now.
  Json cluster = Json::object();
  auto traffic = [](const ClusterTraffic& t) {
    return Json{{"workers", t.workers},
                {"bytes_sent", t.bytes_sent},
                {"bytes_received", t.bytes_received},
                {"images_sent", t.images_sent},
                {"images_shared", t.images_shared}};
  };
  if (summary_.extraction.cluster.workers > 0) {
    cluster["extract"] = traffic(summary_.extraction.cluster);
  }
  if (summary_.matching.cluster.workers > 0) {
    cluster["match"] = traffic(summary_.matching.cluster);
  }
  if (!cluster.empty()) j["cluster"] = cluster;
  // Where the match stage's time went this run (thread-seconds).
  const MatchSummary& m = summary_.matching;
  if (m.pairs_matched > 0 && m.cluster.workers == 0) {
    j["match_thread_s"] = Json{{"matching", m.matching_s},
                               {"verification", m.verification_s},
                               {"reading", m.reading_s},
                               {"writing", m.writing_s}};
  }
  j["backend"] = summary_.matching.backend.empty()
                     ? j.value("backend", std::string("cpu"))
                     : summary_.matching.backend;
  WriteFileAtomically(path, JsonText(j) + "\n");
}

// 6. Report.
double PipelineRun::Report() {
  Timer timer;
  summary_.pairs_selected =
      TextFile::Read(ws_.pairs_list().string()).lines.size();
  WriteRunTimings();
  summary_.report_path = ws_.report_html().string();
  WriteRunReport(o_.out, summary_.report_path);
  Note("report", summary_.report_path);
  return timer.ElapsedSeconds();
}

}  // namespace

const std::vector<std::string>& RunStageNames() {
  static const std::vector<std::string> names = {"priors", "pairs", "extract",
                                                 "match",  "map",   "report"};
  return names;
}

void RunOptions::Check() const {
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
  if (progress < -1 || progress > 1) {
    throw std::invalid_argument("progress must be -1 (auto), 0 or 1");
  }
  if (num_threads < 0) throw std::invalid_argument("num_threads must be >= 0");
  pairs.Check();
  matching.Check();
  map.Check();
}

RunSummary RunPipeline(const RunOptions& options) {
  if (options.images.empty()) {
    throw InputError("give --images (the image folder)");
  }
  if (options.out.empty())
    throw InputError("give --out (the workspace folder)");
  options.Check();
  return PipelineRun(options).Run();
}

std::string RunBriefReport(const RunSummary& s) {
  return BriefReport(
      Json::parse(ReadFileBytes((fs::path(s.out) / "summary.json").string())),
      s.timings_s, s.skipped_stages, s.report_path);
}

}  // namespace obsfm
