#include "obsfm/exe/flags.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "obsfm/pipeline/workspace.h"
#include "obsfm/scene/colmap_camera.h"
#include "obsfm/util/error.h"
#include "obsfm/util/logging.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"

namespace fs = std::filesystem;

namespace obsfm::cli {

void AddMethodFlag(CLI::App* cmd, std::string& method) {
  cmd->add_option("--method", method, "pair selection method")
      ->check(CLI::IsMember(PairMethodNames()))
      ->capture_default_str();
}

// A whole number >= 0, said in those words (CLI11's NonNegativeNumber
// prints its bound, DBL_MAX, as 309 digits).
const CLI::Validator kNonNegativeInteger(
    [](std::string& text) -> std::string {
      int64_t value = 0;
      if (!CLI::detail::lexical_cast(text, value) || value < 0) {
        return "must be a whole number >= 0 (not " + EchoText(text, 40) + ")";
      }
      return "";
    },
    "NONNEGATIVE");

namespace {

// "" when `path` is a `folder` (or a file) this process may read, else why
// not, in the system's words.
std::string ReadablePathProblem(const std::string& path, bool folder) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    return errno == ENOENT ? fmt::format("{}: no such {}", EchoText(path, 200),
                                         folder ? "folder" : "file")
                           : fmt::format("{}: {}", EchoText(path, 200),
                                         std::strerror(errno));
  }
  if (folder != S_ISDIR(st.st_mode)) {
    return fmt::format("{}: is {}", EchoText(path, 200),
                       folder ? "not a folder" : "a folder, not a file");
  }
  if (::access(path.c_str(), folder ? R_OK | X_OK : R_OK) != 0) {
    return fmt::format("{}: may not be read ({})", EchoText(path, 200),
                       std::strerror(errno));
  }
  return "";
}

}  // namespace

const CLI::Validator kReadableFolder(
    [](std::string& path) { return ReadablePathProblem(path, true); },
    "FOLDER");
const CLI::Validator kReadableFile(
    [](std::string& path) { return ReadablePathProblem(path, false); }, "FILE");

void AddThreadsFlag(CLI::App* cmd, int& threads) {
  cmd->add_option("--threads", threads, "worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(kNonNegativeInteger);
}

void AddColmapCameraModelFlag(CLI::App* cmd, std::string& model) {
  cmd->add_option("--colmap-camera-model", model,
                  "COLMAP camera model of the database: auto (the simplest "
                  "that holds the intrinsics) or " +
                      Join(ColmapModelNames(), ", "))
      ->capture_default_str()
      ->check(CheckedBy(&ExtractionOptions::colmap_camera_model));
}

void AddDatabaseSchemaFlag(CLI::App* cmd,
                           std::optional<DatabaseSchema>& schema) {
  cmd->add_option_function<std::string>(
         "--database-schema",
         [&schema](const std::string& name) {
           schema = DatabaseSchemaFromName(name);
         },
         "COLMAP schema of a new database: 3.8 (default; what Debian's "
         "COLMAP reads) or 4 (COLMAP 4.x: rigs, frames, pose priors); an "
         "existing database keeps its own")
      ->check(CLI::IsMember({"3.8", "4"}));
}

void AddImageLimitFlag(CLI::App* cmd, ImageReadOptions& image) {
  cmd->add_option_function<double>(
         "--max-image-megapixels",
         [&image](double megapixels) {
           image.max_pixels = std::llround(megapixels * 1e6);
         },
         fmt::format("images declaring more pixels are refused from their "
                     "header, never decoded (default {:g})",
                     ImageReadOptions().max_pixels / 1e6))
      ->check(CLI::Range(1e-3, 1e5));
}

void AddFeatureFlags(CLI::App* cmd, SiftExtractionOptions& sift) {
  cmd->add_option("--max-image-size", sift.max_image_size,
                  "larger images are downsampled for detection")
      ->capture_default_str()
      ->check(CheckedBy(&SiftExtractionOptions::max_image_size));
  cmd->add_option("--max-features", sift.max_num_features,
                  "features per image before extra orientations")
      ->capture_default_str()
      ->check(CheckedBy(&SiftExtractionOptions::max_num_features));
  cmd->add_option("--sift-first-octave", sift.first_octave,
                  "first SIFT octave: -1 upsamples the image once (COLMAP), "
                  "0 starts at its own size (SiftGPU's default, the paper's "
                  "setting): about a quarter of the pixels to blur")
      ->capture_default_str()
      ->check(CheckedBy(&SiftExtractionOptions::first_octave));
}

void ComputeFlags::Add(CLI::App* cmd) {
  cmd->add_option("--backend", backend,
                  "compute backend: auto (a GPU through Vulkan, else OpenCL, "
                  "else the CPU), vulkan, opencl, cpu")
      ->check(CLI::IsMember(BackendNames()))
      ->capture_default_str();
  cmd->add_option("--device", device,
                  "device index or name substring (obsfm devices); under "
                  "mpirun a comma list, one per rank of a node")
      ->check(CLI::Validator(
          [](std::string& list) { return DeviceListProblem(list); },
          "DEVICE[,DEVICE...]"));
}

ComputeRequest ComputeFlags::Request() const {
  return {ParseBackend(backend), DeviceOfLocalRank(device, local_rank)};
}

ComputeRequest ComputeFlags::RequestFor(const std::string& what) const {
  const ComputeRequest request = Request();
  if (request.backend != ComputeBackend::kVulkan &&
      request.backend != ComputeBackend::kOpenCl) {
    return request;
  }
  const auto implementations = ComputeRegistry::Default().Implementations();
  const auto it = implementations.find(what);
  if (it != implementations.end() && it->second.count(request.backend)) {
    return request;
  }
  spdlog::info("{}: no {} implementation yet; that stage runs on the cpu",
               backend, what);
  return {ComputeBackend::kCpu, ""};
}

namespace {

// Ours: an earlier output of pairs, map or run is in `folder` (rerunning
// replaces it). Else the first entry that is not `allowed` (map's database,
// or its journal): a COLMAP sparse/ or another tool's pairs.txt is not ours
// to replace. "" when there is none.
std::string ForeignEntry(const fs::path& folder, const std::string& allowed) {
  for (const char* ours :
       {"pairs.json", "summary.json", Workspace::kRecordName}) {
    if (fs::exists(folder / ours)) return "";
  }
  std::error_code ec;
  const fs::path keep =
      allowed.empty() ? fs::path() : fs::weakly_canonical(allowed, ec);
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const fs::path here = fs::weakly_canonical(entry.path(), ec);
    if (keep.empty() ||
        (here != keep && here.string() != keep.string() + "-journal")) {
      return entry.path().filename().string();
    }
  }
  return "";
}

}  // namespace

void MakeOutputFolder(const std::string& out, const std::string& allowed) {
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) {
    throw InputError(out, 0, "exists and is not a folder");
  }
  if (fs::is_directory(out, ec)) {
    if (const std::string name = ForeignEntry(out, allowed); !name.empty()) {
      throw InputError(
          out, 0,
          fmt::format("exists and holds \"{}\" but no output of obsfm "
                      "(pairs.json, summary.json): give a new or empty --out, "
                      "nothing there is replaced",
                      EchoText(name, 60)));
    }
  }
  CreateWritableFolder(out);
}

void AddSelfCalibrationFlags(CLI::App* cmd, IncrementalMapperOptions& m) {
  cmd->add_flag("--refine-principal-point", m.ba.refine_principal_point,
                "self-calibration also refines cx, cy");
  cmd->add_flag("!--no-refine-focal", m.ba.refine_focal,
                "keep the focal lengths of the priors");
  cmd->add_flag("!--no-refine-distortion", m.ba.refine_radial,
                "keep k1, k2 of the priors");
  cmd->add_flag("--refine-tangential", m.ba.refine_tangential,
                "self-calibration also refines p1, p2");
  cmd->add_option("--focal-prior-sigma", m.ba.focal_prior_sigma,
                  "standard deviation of a known focal length (rig file, "
                  "EXIF) as a share of it (0 = no prior)")
      ->capture_default_str()
      ->check(CheckedBy(&BundleAdjustmentOptions::focal_prior_sigma));
  cmd->add_option("--distortion-prior-sigma", m.ba.distortion_prior_sigma_px,
                  "standard deviation of a rig file's distortion curve, "
                  "pixels (0 = no prior)")
      ->capture_default_str()
      ->check(CheckedBy(&BundleAdjustmentOptions::distortion_prior_sigma_px));
  cmd->add_option("--max-focal-change", m.calibration.max_focal_change,
                  "a refined focal length further than this share from its "
                  "prior is held there, unless the data require it "
                  "(reported either way)")
      ->capture_default_str()
      ->check(CheckedBy(&SelfCalibrationOptions::max_focal_change));
  cmd->add_option("--max-focal-change-rejected",
                  m.calibration.max_focal_change_rejected,
                  "... but never further than this share, whatever the data "
                  "say")
      ->capture_default_str()
      ->check(CheckedBy(&SelfCalibrationOptions::max_focal_change_rejected));
  cmd->add_option("--calibration-min-images", m.calibration.min_images,
                  "refine a camera's intrinsics only once this many of its "
                  "images are oriented")
      ->capture_default_str()
      ->check(CheckedBy(&SelfCalibrationOptions::min_images));
  cmd->add_option("--calibration-min-observations",
                  m.calibration.min_observations,
                  "... and once they hold this many observations")
      ->capture_default_str()
      ->check(CheckedBy(&SelfCalibrationOptions::min_observations));
  cmd->add_option(
         "--calibration-min-view-spread",
         m.calibration.min_focal_view_spread_deg,
         "... and its focal length once the model's optical axes spread "
         "this many degrees (translations alone cannot observe it)")
      ->capture_default_str()
      ->check(CheckedBy(&SelfCalibrationOptions::min_focal_view_spread_deg));
  cmd->add_flag("!--keep-two-view-tracks", m.ignore_two_view_tracks,
                "also triangulate tracks of two images after the initial "
                "pair (COLMAP ignores them)");
}

void AddMapperKindFlag(CLI::App* cmd, MapStageOptions& map) {
  cmd->add_option_function<std::string>(
         "--mapper",
         [&map](const std::string& kind) {
           map.mapper_kind = kind == "global"
                                 ? MapStageOptions::MapperKind::kGlobal
                                 : MapStageOptions::MapperKind::kIncremental;
         },
         "incremental, or global: rotation averaging from the attitude "
         "priors and positioning from the GNSS priors, then bundle adjustment "
         "(needs GNSS priors)")
      ->check(CLI::IsMember({"incremental", "global"}))
      ->default_str("incremental");
}

void AddRollingShutterFlag(CLI::App* cmd, MapStageOptions& map) {
  cmd->add_option_function<std::string>(
         "--rolling-shutter",
         [&map](const std::string& mode) {
           map.rolling_shutter = *RollingShutterModeFromName(mode);
         },
         "auto: model the rolling shutter of every camera with a readout "
         "time (rig file readout_ms, XMP Camera:LineReadoutTime, the "
         "camera table); on: require one for every camera; off: model all "
         "as global shutters")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->default_str("auto");
}

void AddRepairFlags(CLI::App* cmd, RepairOptions& r) {
  cmd->add_flag("!--no-repair", r.enabled,
                "no extra pairs matched for weakly registered images");
  cmd->add_option("--repair-max-pairs-per-image", r.max_pairs_per_image,
                  "the repair stops when all matched pairs reach this many "
                  "per image")
      ->capture_default_str()
      ->check(CheckedBy(&RepairOptions::max_pairs_per_image));
  cmd->add_option("--repair-min-multiview-features", r.min_multiview_features,
                  "an image with fewer features in tracks of three or more "
                  "images is weak")
      ->capture_default_str()
      ->check(CheckedBy(&RepairOptions::min_multiview_features));
}

void AddTruthFlags(CLI::App* cmd, std::string& truth, std::string& truth_rig) {
  CLI::Option* with_truth =
      cmd->add_option("--truth", truth,
                      "true poses (POS format, e.g. a rendered block's "
                      "truth.csv): pose error after a similarity in "
                      "summary.json")
          ->check(kReadableFile);
  // Without the truth it would be read by nothing, and said by nothing.
  cmd->add_option("--truth-rig", truth_rig,
                  "the rig of the truth file (default: --rig)")
      ->check(kReadableFile)
      ->needs(with_truth);
}

void AddBlockFlags(CLI::App* cmd, SyntheticBlockOptions& block) {
  cmd->add_option("--strips", block.strips)
      ->capture_default_str()
      ->check(CheckedBy(&SyntheticBlockOptions::strips));
  cmd->add_option("--exposures", block.exposures_per_strip,
                  "exposures per strip")
      ->capture_default_str()
      ->check(CheckedBy(&SyntheticBlockOptions::exposures_per_strip));
  cmd->add_option("--width", block.image_width, "image width, pixels")
      ->capture_default_str()
      ->check(CheckedBy(&SyntheticBlockOptions::image_width));
  cmd->add_option("--height", block.image_height, "image height, pixels")
      ->capture_default_str()
      ->check(CheckedBy(&SyntheticBlockOptions::image_height));
  cmd->add_option("--seed", block.seed, "scene and flight seed")
      ->capture_default_str()
      ->check(kNonNegativeInteger);  // -1 would wrap to 4294967295
}

namespace {

constexpr char kNoModel[] = "no model: ";

}  // namespace

void PrintWarnings(const std::vector<std::string>& warnings) {
  for (const std::string& w : warnings) {
    // ThrowIfNoModel says it as the error; WarnOnce said it as it came.
    if (w.rfind(kNoModel, 0) == 0 || WarnedOnce(w)) continue;
    fmt::print(stderr, "warning: {}\n", w);
  }
}

void ThrowIfNoModel(size_t models,
                    const std::map<std::string, std::string>& unregistered,
                    const std::vector<std::string>& warnings) {
  if (models > 0) return;
  // The mapper's most common reason for leaving an image out says why.
  std::map<std::string, size_t> reasons;
  for (const auto& [name, why] : unregistered) ++reasons[why];
  const auto top = std::max_element(
      reasons.begin(), reasons.end(),
      [](const auto& a, const auto& b) { return a.second < b.second; });
  std::string why = "too few verified matches to initialise";
  for (const std::string& w : warnings) {
    if (w.rfind(kNoModel, 0) == 0) why = w.substr(sizeof(kNoModel) - 1);
  }
  if (top != reasons.end()) {
    why = fmt::format("{} of {} images: {}", top->second, unregistered.size(),
                      top->first);
  }
  throw NoResultError(fmt::format(
      "no model: no image could be oriented ({}); what was computed is "
      "kept, summary.json says more",
      why));
}

void ThrowIfNoModel(const MapSummary& map) {
  ThrowIfNoModel(map.models.size(), map.unregistered, map.warnings);
}

void PrintRunSummary(const RunSummary& s) {
  PrintWarnings(s.warnings);
  fmt::print("{}", RunBriefReport(s));
  // summary.json: also when the map stage was done before.
  const auto j = nlohmann::json::parse(
      ReadFileBytes((std::filesystem::path(s.out) / "summary.json").string()));
  ThrowIfNoModel(j.value("models", nlohmann::json::array()).size(),
                 j.value("unregistered", std::map<std::string, std::string>()),
                 j.value("warnings", std::vector<std::string>()));
}

}  // namespace obsfm::cli
