#include "obsfm/pipeline/map_stage.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <stdexcept>

#include "obsfm/geometry/geodetic.h"
#include "obsfm/image/image_file.h"
#include "obsfm/io/colmap_model.h"
#include "obsfm/io/database.h"
#include "obsfm/pipeline/mapper_input.h"
#include "obsfm/priors/gcp_positions.h"
#include "obsfm/priors/gcp_reader.h"
#include "obsfm/scene/colmap_camera.h"
#include "obsfm/sfm/georeferencing/flight_track.h"
#include "obsfm/util/error.h"
#include "obsfm/util/json_text.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"
#include "obsfm/util/timer.h"
#include "obsfm/util/work_queue.h"

namespace fs = std::filesystem;

namespace obsfm {
namespace {

ModelStats StatsOf(Reconstruction& rec) {
  ModelStats s;
  s.images = rec.NumRegistered();
  s.points = rec.points().size();
  s.observations = rec.NumObservations();
  s.mean_track_length = s.points ? double(s.observations) / s.points : 0.0;
  s.reprojection_rmse_px = rec.UpdateErrors();
  return s;
}

// The model in the GCP file's CRS: camera centres as CSV (with ENU beside
// them) and the points as a binary PLY of doubles (projected coordinates
// need more than float's 7 digits).
void ExportInCrs(const Reconstruction& rec, const Eigen::Vector2d& origin,
                 const std::string& crs, const fs::path& folder) {
  fs::create_directories(folder);
  const LocalEnuFrame frame(origin.x(), origin.y(), 0.0);
  const std::vector<int64_t> ids = rec.RegisteredImageIds();
  std::vector<Eigen::Vector3d> llh;
  for (const int64_t id : ids)
    llh.push_back(frame.ToGeodetic(rec.images.at(id).Center()));
  std::vector<int64_t> point_ids;
  for (const auto& [id, p] : rec.points()) point_ids.push_back(id);
  std::sort(point_ids.begin(), point_ids.end());
  for (const int64_t id : point_ids)
    llh.push_back(frame.ToGeodetic(rec.point(id).xyz));
  const std::vector<Eigen::Vector3d> xyz = Wgs84ToCrs(crs, llh, "GCP CRS");
  std::string csv = "# " + crs + "\nimage,x,y,z,east,north,up\n";
  for (size_t i = 0; i < ids.size(); ++i) {
    const Eigen::Vector3d enu = rec.images.at(ids[i]).Center();
    // 9 decimals: a geographic CRS needs them (1e-9 deg is 0.1 mm).
    csv += fmt::format("{},{:.9f},{:.9f},{:.4f},{:.4f},{:.4f},{:.4f}\n",
                       rec.images.at(ids[i]).name, xyz[i].x(), xyz[i].y(),
                       xyz[i].z(), enu.x(), enu.y(), enu.z());
  }
  WriteFileAtomically((folder / "cameras.csv").string(), csv);
  std::string ply = fmt::format(
      "ply\nformat binary_little_endian 1.0\ncomment crs {}\nelement vertex "
      "{}\nproperty double x\nproperty double y\nproperty double z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "end_header\n",
      crs, point_ids.size());
  for (size_t i = 0; i < point_ids.size(); ++i) {
    const Eigen::Vector3d& p = xyz[ids.size() + i];
    ply.append(reinterpret_cast<const char*>(p.data()), 3 * sizeof(double));
    ply.append(
        reinterpret_cast<const char*>(rec.point(point_ids[i]).color.data()), 3);
  }
  WriteFileAtomically((folder / "points.ply").string(), ply);
}

// Mean colour of each point's observations, the images read in parallel;
// the images that could not be read are added to `unread` (their
// observations give no colour).
void ColourPoints(const std::string& folder, int num_threads,
                  Reconstruction* rec, std::set<std::string>* unread) {
  // Per point: the sum of its observations' colours (whole numbers: exact
  // in any order) and how many.
  struct ColourSum {
    Eigen::Vector3d rgb = Eigen::Vector3d::Zero();
    int count = 0;
  };
  struct ImageColours {
    bool read = false;
    std::vector<std::pair<int64_t, cv::Vec3b>> samples;
  };
  const std::vector<int64_t> ids = rec->RegisteredImageIds();
  auto read = [&](size_t k) {
    ImageColours out;
    const SfmImage& image = rec->images.at(ids[k]);
    if (!IsConfinedName(image.name)) return out;  // never outside the folder
    const CameraIntrinsics& camera =
        rec->cameras.at(image.camera_id).intrinsics;
    cv::Mat bgr;
    try {
      const fs::path path = fs::path(folder) / image.name;
      // The long side still 1000 px or more: each colour the mean of a few
      // pixels.
      const int reduction =
          LargestDecodeReduction(std::max(camera.width, camera.height), 1000);
      bgr = ReadImageFileReduced(path.string(), cv::IMREAD_COLOR, reduction, {},
                                 nullptr);
    } catch (const InputError&) {
      return out;
    }
    out.read = true;
    const double sx = double(bgr.cols) / camera.width,
                 sy = double(bgr.rows) / camera.height;
    for (size_t i = 0; i < image.points2D.size(); ++i) {
      const int64_t pid = image.point3D_ids[i];
      if (pid < 0) continue;
      const int x =
          std::clamp(int(image.points2D[i].x() * sx), 0, bgr.cols - 1);
      const int y =
          std::clamp(int(image.points2D[i].y() * sy), 0, bgr.rows - 1);
      out.samples.emplace_back(pid, bgr.at<cv::Vec3b>(y, x));
    }
    return out;
  };
  std::map<int64_t, ColourSum> sums;
  auto add = [&](size_t k, ImageColours& colours) {
    if (!colours.read) unread->insert(rec->images.at(ids[k]).name);
    for (const auto& [pid, c] : colours.samples) {
      ColourSum& s = sums[pid];
      s.rgb += Eigen::Vector3d(c[2], c[1], c[0]);
      ++s.count;
    }
  };
  WorkQueue(num_threads).Run<ImageColours>(ids.size(), read, add);
  for (const auto& [pid, s] : sums) {
    const Eigen::Vector3d mean = s.rgb / s.count;
    for (int c = 0; c < 3; ++c) {
      rec->mutable_point(pid).color[c] =
          static_cast<uint8_t>(std::lround(std::clamp(mean[c], 0.0, 255.0)));
    }
  }
}

// The GCP file in the model's ENU frame, checked against the database's
// image names before anything is computed.
std::vector<GroundControlPoint> LoadGroundControl(
    const MapInput& input, const MapperInput& scene,
    const std::map<std::string, int64_t>& image_ids,
    const std::optional<Eigen::Vector2d>& known_origin, Eigen::Vector2d* origin,
    std::string* crs) {
  GcpFile file = ReadGcpFile(input.gcp_path);
  *crs = file.crs;
  // Observations in images the run has dropped (with a warning) go too.
  std::erase_if(file.observations, [&](const GcpObservation& o) {
    if (!input.dropped_images.count(o.image)) return false;
    spdlog::warn("{}:{}: image '{}' was skipped; observation ignored",
                 input.gcp_path, o.line, o.image);
    return true;
  });
  for (const GcpObservation& o : file.observations) {
    auto it = image_ids.find(o.image);
    if (it == image_ids.end()) {
      throw InputError(input.gcp_path, o.line,
                       "image '" + o.image + "' is not in the database");
    }
    const SfmImage& image = scene.scene.images.at(it->second);
    const CameraIntrinsics& k =
        scene.scene.cameras.at(image.camera_id).intrinsics;
    if (o.pixel.x() < 0 || o.pixel.y() < 0 || o.pixel.x() > k.width ||
        o.pixel.y() > k.height) {
      throw InputError(
          input.gcp_path, o.line,
          fmt::format("pixel ({}, {}) lies outside the {}x{} "
                      "image {}",
                      o.pixel.x(), o.pixel.y(), k.width, k.height, o.image));
    }
  }
  const std::vector<Eigen::Vector3d> enu =
      GcpPositionsInFrame(file, known_origin, origin);
  std::map<std::string, size_t> index;
  std::map<std::pair<std::string, std::string>, int> seen;  // gcp, image
  size_t repeats = 0;
  std::string first_repeat;
  std::vector<GroundControlPoint> gcps;
  for (size_t i = 0; i < file.observations.size(); ++i) {
    const GcpObservation& o = file.observations[i];
    if (auto [at, fresh] = seen.try_emplace({o.gcp, o.image}, o.line); !fresh) {
      // One warning for all repeats, the first named.
      if (repeats++ == 0) {
        first_repeat = fmt::format(
            "{}:{}: '{}' in '{}' again (first on line {})", input.gcp_path,
            o.line, EchoText(o.gcp, 40), EchoText(o.image, 60), at->second);
      }
      continue;
    }
    auto [it, inserted] = index.try_emplace(o.gcp, gcps.size());
    if (inserted) {
      GroundControlPoint g;
      g.name = o.gcp;
      g.check = o.role == GcpRole::kCheck;
      g.known = enu[i];
      g.line = o.line;
      gcps.push_back(std::move(g));
    }
    gcps[it->second].observations.push_back({image_ids.at(o.image), o.pixel});
  }
  if (repeats > 0) {
    spdlog::warn("{}; {} repeated observation{} ignored", first_repeat, repeats,
                 repeats == 1 ? "" : "s");
  }
  return gcps;
}

// The cameras of a model with their self-calibration state.
std::vector<CameraReport> CameraReportsOf(const Reconstruction& rec,
                                          const SelfCalibrationState& state) {
  std::vector<CameraReport> reports;
  for (const auto& [id, camera] : rec.cameras) {
    CameraReport r{camera, {}};
    auto it = state.cameras.find(id);
    if (it != state.cameras.end()) r.calibration = it->second;
    reports.push_back(r);
  }
  return reports;
}

// The readout times the mapper models, per the mode: off drops them all;
// on refuses a camera that images use without one, naming it.
void ApplyRollingShutterMode(MapStageOptions::RollingShutterMode mode,
                             const std::string& database_path,
                             Reconstruction* scene) {
  using Mode = MapStageOptions::RollingShutterMode;
  if (mode == Mode::kOff) {
    for (auto& [id, camera] : scene->cameras) camera.readout_s = 0;
    return;
  }
  if (mode != Mode::kOn) return;
  for (const auto& [id, image] : scene->images) {
    if (scene->cameras.at(image.camera_id).RollingShutter()) continue;
    throw InputError(
        database_path, 0,
        fmt::format("--rolling-shutter on: camera {} (of {}) has no readout "
                    "time; give readout_ms in the rig file, or use "
                    "--rolling-shutter auto",
                    image.camera_id, EchoText(image.name, 200)));
  }
}

// Rolling-shutter images with capture times: the GNSS track's velocities,
// and one warning per camera whose readout is longer than its shortest
// interval between two exposures (a wrong readout time, or wrong capture
// times: no camera reads its next frame before the last one's rows).
void UseFlightTrack(Reconstruction* scene, MapSummary* summary) {
  const bool rolling = std::any_of(
      scene->cameras.begin(), scene->cameras.end(),
      [](const auto& entry) { return entry.second.RollingShutter(); });
  if (!rolling) return;
  const FlightTrackOptions track;
  summary->track_velocities = SetTrackVelocities(track, scene);
  for (const CaptureInterval& c : ShortestCaptureIntervals(track, *scene)) {
    const double readout_s = scene->cameras.at(c.camera_id).readout_s;
    if (readout_s <= c.interval_s) continue;
    const std::string warning = fmt::format(
        "rolling shutter: camera {} reads its rows in {:.1f} ms, longer than "
        "the {:.1f} ms between {} and {}: a wrong readout time or wrong "
        "capture times",
        c.camera_id, readout_s * 1000, c.interval_s * 1000, c.image1, c.image2);
    if (std::find(summary->warnings.begin(), summary->warnings.end(),
                  warning) != summary->warnings.end()) {
      continue;  // said in an earlier pass
    }
    spdlog::warn("map: {}", warning);
    summary->warnings.push_back(warning);
  }
}

// Step 1 of MapDatabase: the mapper's input from the database, with GNSS
// sigmas and exposures, and the ground control points.
MapperInput LoadTracks(const MapInput& input, const MapStageOptions& options,
                       const std::set<uint64_t>& only_pairs,
                       MapSummary* summary_out,
                       std::vector<GroundControlPoint>* gcps) {
  MapSummary& summary = *summary_out;
  MapperInput mapper_input;
  std::optional<Eigen::Vector2d> gps_origin;  // of COLMAP's GPS priors
  std::set<int64_t> sigmas_from_database;     // 4.x's covariances
  {
    const Database db = Database::OpenExisting(input.database_path);
    mapper_input = LoadMapperInput(
        db, only_pairs.empty() ? nullptr : &only_pairs, &gps_origin,
        input.enu_origin_lat_lon, &sigmas_from_database);
    summary.pairs_selected = !input.selected_pairs.empty()
                                 ? input.selected_pairs.size()
                             : only_pairs.empty() ? db.NumRows("matches")
                                                  : only_pairs.size();
  }
  ApplyRollingShutterMode(options.rolling_shutter, input.database_path,
                          &mapper_input.scene);
  summary.rolling_shutter = RollingShutterModeName(options.rolling_shutter);
  summary.images_total = mapper_input.scene.images.size();
  summary.enu_origin_lat_lon =
      input.enu_origin_lat_lon ? input.enu_origin_lat_lon : gps_origin;
  summary.colmap_gps_priors = gps_origin.has_value();
  if (!input.gcp_path.empty()) {
    std::map<std::string, int64_t> image_ids;
    for (const auto& [id, image] : mapper_input.scene.images) {
      image_ids[image.name] = id;
    }
    Eigen::Vector2d origin;
    *gcps = LoadGroundControl(input, mapper_input, image_ids,
                              summary.enu_origin_lat_lon, &origin,
                              &summary.gcp_crs);
    summary.enu_origin_lat_lon = origin;
    summary.has_gcps = true;
  }
  summary.pairs_verified = mapper_input.pairs.size();
  summary.tracks = mapper_input.tracks.tracks.size();
  for (auto& [id, image] : mapper_input.scene.images) {
    auto exposure = input.exposures.find(image.name);
    if (exposure != input.exposures.end()) image.exposure = exposure->second;
    auto it = input.prior_sigmas.find(image.name);
    if (it != input.prior_sigmas.end()) {
      image.prior_sigma = Eigen::Vector3d(it->second.first, it->second.first,
                                          it->second.second);
    } else if (!sigmas_from_database.count(id)) {
      image.prior_sigma = Eigen::Vector3d(options.default_sigma_xy_m,
                                          options.default_sigma_xy_m,
                                          options.default_sigma_z_m);
    }
    if (auto t = input.capture_times.find(image.name);
        t != input.capture_times.end()) {
      image.capture_time_s = t->second;
    }
  }
  UseFlightTrack(&mapper_input.scene, &summary);
  return mapper_input;
}

// The global mapper's options from the map stage's: triangulation,
// filtering, adjustment and self-calibration as the incremental mapper's.
GlobalMapperOptions GlobalOptionsOf(const MapStageOptions& options) {
  GlobalMapperOptions g = options.global;
  const IncrementalMapperOptions& m = options.mapper;
  g.triangulation = m.triangulation;
  g.ignore_two_view_tracks = m.ignore_two_view_tracks;
  g.filter_max_error_px = m.filter_max_error_px;
  g.filter_min_tri_angle_deg = m.filter_min_tri_angle_deg;
  g.ba = m.ba;
  g.calibration = m.calibration;
  g.min_model_size = m.min_model_size;
  g.multiple_models = m.multiple_models;
  g.abs_pose_max_error_px = m.abs_pose_max_error_px;
  g.abs_pose_min_num_inliers = m.abs_pose_min_num_inliers;
  g.progress = m.progress;
  g.num_threads = options.num_threads;
  return g;
}

// Images that end beyond the fit's inlier bound from their GNSS prior, in
// a warning (summary.json gnss.outliers lists them all).
void WarnFarFromPriors(const GeoreferenceResult& fit, MapSummary* summary) {
  if (fit.outliers.empty()) return;
  std::vector<std::string> names;
  for (const auto& [image, metres] : fit.outliers) {
    names.push_back(fmt::format("{} {:.1f} m", image, metres));
  }
  summary->warnings.push_back(fmt::format(
      "{} images end beyond the inlier bound from their GNSS prior (a wrong "
      "GNSS position, or a part of the block placed wrongly): {}; see "
      "gnss.outliers",
      fit.outliers.size(), JoinFirst(names, 5)));
}

// The images of at least one verified pair.
size_t ImagesWithPairs(const MapperInput& input) {
  std::set<int64_t> ids;
  for (const VerifiedPair& p : input.pairs) {
    ids.insert({p.image_id1, p.image_id2});
  }
  return ids.size();
}

// The images with a GNSS prior.
size_t ImagesWithGnss(const MapperInput& input) {
  return std::count_if(
      input.scene.images.begin(), input.scene.images.end(),
      [](const auto& entry) { return entry.second.prior_center.has_value(); });
}

std::vector<Reconstruction> RunIncremental(const MapperInput& input,
                                           const MapStageOptions& options,
                                           MapperSummary* summary) {
  IncrementalMapperOptions mapper_options = options.mapper;
  mapper_options.ba.num_threads = options.num_threads;
  return RunIncrementalMapper(input, mapper_options, summary);
}

// The global mapper; where its largest model holds under half of the
// images with a verified pair (GNSS priors that fix no frame: one
// position in every image, or no attitude priors and too few long
// baselines), the incremental mapper's models instead when they hold
// more, with a warning either way.
std::vector<Reconstruction> RunGlobal(const MapperInput& input,
                                      const MapStageOptions& options,
                                      MapSummary* summary) {
  summary->mapper_kind = "global";
  summary->global = GlobalMapperReport();
  std::vector<Reconstruction> models = RunGlobalMapper(
      input, GlobalOptionsOf(options), &summary->mapper, &summary->global);
  if (const size_t n = summary->global.rejected_attitude_priors.size()) {
    summary->warnings.push_back(fmt::format(
        "global mapper: the attitude priors of {} images disagree with the "
        "relative rotations and were not used (see "
        "global_mapper.attitude_priors_rejected)",
        n));
  }
  const size_t placed = models.empty() ? 0 : models[0].NumRegistered();
  const size_t connected = ImagesWithPairs(input);
  if (2 * placed >= connected) return models;
  const auto& why = summary->mapper.unregistered;
  std::string warning = fmt::format(
      "global mapper: its largest model holds {} of the {} images with a "
      "verified pair{}; mapped incrementally",
      placed, connected,
      why.empty() ? ""
                  : fmt::format(" (e.g. {}: {})", why.begin()->first,
                                why.begin()->second));
  MapperSummary incremental;
  std::vector<Reconstruction> others =
      RunIncremental(input, options, &incremental);
  if (others.empty() || others[0].NumRegistered() <= placed) {
    warning += ", which oriented no more: the global models kept";
  } else {
    summary->mapper = incremental;
    summary->mapper_kind = "incremental";
    models = std::move(others);
  }
  spdlog::info("map: {}", warning);
  summary->warnings.push_back(warning);
  return models;
}

// The incremental mapper's largest model short of a twentieth or more of
// the images with a verified pair, in a block with GNSS priors: the global
// mapper too, its models kept when their largest holds more. Images of a
// block of low overlap along its strips share no point with three images,
// so none registers from 2D-3D correspondences; the global mapper places
// them by their relative rotations and GNSS priors.
void GlobalWhereIncrementalFellShort(const MapperInput& input,
                                     const MapStageOptions& options,
                                     std::vector<Reconstruction>* models,
                                     MapSummary* summary) {
  const size_t placed = models->empty() ? 0 : (*models)[0].NumRegistered();
  const size_t connected = ImagesWithPairs(input);
  if (20 * placed >= 19 * connected || ImagesWithGnss(input) < 3) return;
  MapperSummary global_summary;
  GlobalMapperReport report;
  std::vector<Reconstruction> global = RunGlobalMapper(
      input, GlobalOptionsOf(options), &global_summary, &report);
  const size_t global_placed = global.empty() ? 0 : global[0].NumRegistered();
  std::string warning = fmt::format(
      "incremental mapper: its largest model holds {} of the {} images with "
      "a verified pair; mapped by the global mapper too, which oriented {}",
      placed, connected, global_placed);
  if (global_placed > placed) {
    warning += ": the global models kept";
    summary->mapper = global_summary;
    summary->global = report;
    summary->mapper_kind = "global";
    *models = std::move(global);
  } else {
    warning += ": the incremental models kept";
  }
  spdlog::info("map: {}", warning);
  summary->warnings.push_back(warning);
}

// Step 2: the mapper the options name; the global one only for a block
// with GNSS priors (else incremental, with a warning).
std::vector<Reconstruction> RunMapper(const MapperInput& input,
                                      const MapStageOptions& options,
                                      MapSummary* summary) {
  if (options.mapper_kind == MapStageOptions::MapperKind::kGlobal) {
    const size_t with_gnss = ImagesWithGnss(input);
    if (with_gnss >= 3) return RunGlobal(input, options, summary);
    const std::string warning = fmt::format(
        "global mapper: {} of {} images have a GNSS prior (it positions by "
        "them): mapped incrementally",
        with_gnss, input.scene.images.size());
    spdlog::info("map: {}", warning);
    summary->warnings.push_back(warning);
  }
  summary->mapper_kind = "incremental";
  std::vector<Reconstruction> models =
      RunIncremental(input, options, &summary->mapper);
  GlobalWhereIncrementalFellShort(input, options, &models, summary);
  return models;
}

// Steps 0-2 of MapDatabase: the repair before mapping, tracks and the
// mapper, and when the mapper left images out of the largest model and the
// repair finds verified pairs joining them to it, tracks and mapper again.
template <typename Stage>
std::vector<Reconstruction> RepairAndMap(
    const MapInput& input, const MapStageOptions& options, const Stage& stage,
    MapSummary* summary_out, std::vector<GroundControlPoint>* gcps) {
  MapSummary& summary = *summary_out;
  const bool repair_on = options.repair.enabled &&
                         !input.repair_candidates.empty() &&
                         input.only_pairs.empty();
  RepairOptions repair = options.repair;
  repair.matching.num_threads = options.num_threads;
  Timer t0;
  if (repair_on) {
    summary.repair =
        RepairWeakImages(input.database_path, input.repair_candidates,
                         input.selected_pairs, repair);
  }
  stage("repair", t0);
  for (int pass = 0;; ++pass) {
    Timer t1;
    // The repair's pairs with the selection's (none else: a rerun maps
    // what the first run did), or what the input names.
    const std::set<uint64_t>& only_pairs =
        repair_on ? summary.repair.pair_ids : input.only_pairs;
    MapperInput mapper_input =
        LoadTracks(input, options, only_pairs, &summary, gcps);
    stage("tracks", t1);
    Timer t2;
    std::vector<Reconstruction> models =
        RunMapper(mapper_input, options, &summary);
    summary.unregistered = summary.mapper.unregistered;
    stage("mapper", t2);
    std::set<std::string> oriented;
    if (!models.empty()) {
      for (const int64_t id : models[0].RegisteredImageIds()) {
        oriented.insert(models[0].images.at(id).name);
      }
    }
    if (!repair_on || pass > 0 || oriented.empty() ||
        oriented.size() == summary.images_total) {
      return models;
    }
    Timer tr;
    const size_t verified =
        RepairUnorientedImages(input.database_path, input.repair_candidates,
                               oriented, repair, &summary.repair);
    stage("repair", tr);
    if (verified == 0) return models;
    spdlog::info("map: {} pairs verified for images left out: mapping again",
                 verified);
    summary.repair.remapped = true;
    summary.mapper = MapperSummary();
  }
}

}  // namespace

std::optional<MapStageOptions::RollingShutterMode> RollingShutterModeFromName(
    const std::string& name) {
  using Mode = MapStageOptions::RollingShutterMode;
  if (name == "auto") return Mode::kAuto;
  if (name == "on") return Mode::kOn;
  if (name == "off") return Mode::kOff;
  return std::nullopt;
}

const char* RollingShutterModeName(MapStageOptions::RollingShutterMode mode) {
  using Mode = MapStageOptions::RollingShutterMode;
  return mode == Mode::kOn ? "on" : mode == Mode::kOff ? "off" : "auto";
}

void MapStageOptions::Check() const {
  repair.Check();
  mapper.Check();
  if (!(default_sigma_xy_m > 0) || !(default_sigma_z_m > 0)) {
    throw std::invalid_argument("default GNSS sigmas must be > 0");
  }
  if (colmap_camera_model != "auto" &&
      !ColmapModelFromName(colmap_camera_model)) {
    throw std::invalid_argument("colmap_camera_model must be auto or one of " +
                                Join(ColmapModelNames(), ", "));
  }
}

void AddPriorsToMapInput(const PriorBlock& block,
                         const MapStageOptions& options, MapInput* input) {
  if (block.enu) {
    input->enu_origin_lat_lon =
        Eigen::Vector2d(block.enu->lat0(), block.enu->lon0());
  }
  for (const ImagePrior& image : block.images) {
    input->exposures[image.name] = image.exposure;
    if (image.time_s) input->capture_times[image.name] = *image.time_s;
    if (image.sigma_xy || image.sigma_z) {
      input->prior_sigmas[image.name] = {
          image.sigma_xy.value_or(options.default_sigma_xy_m),
          image.sigma_z.value_or(options.default_sigma_z_m)};
    }
  }
}

std::map<std::string, PoseSample> ReadTruthFile(const std::string& truth_path,
                                                const std::string& rig_path) {
  const PriorBlock block = BuildPriorBlock(
      ReadPosFile(truth_path), ReadRigFile(rig_path), PriorOptions());
  std::map<std::string, PoseSample> poses;
  for (const ImagePrior& image : block.images) {
    poses[image.name] = {Eigen::Quaterniond(image.pose.cam_from_world),
                         image.pose.center};
  }
  return poses;
}

namespace {

// Adds a stage's time to the summary: a stage done twice (repair, tracks,
// mapper) adds to its time.
void StageDone(const std::string& name, const Timer& t, MapSummary* summary) {
  auto& timings = summary->timings_s;
  auto it =
      std::find_if(timings.begin(), timings.end(),
                   [&](const auto& entry) { return entry.first == name; });
  if (it == timings.end()) {
    timings.push_back({name, t.ElapsedSeconds()});
  } else {
    it->second += t.ElapsedSeconds();
  }
  spdlog::info("map: stage {} done in {:.2f} s", name, t.ElapsedSeconds());
}

void WarnAboutModels(const std::vector<Reconstruction>& models,
                     MapSummary* summary) {
  if (models.empty()) {
    summary->warnings.push_back(
        "no model: too few verified matches to initialise");
  } else if (models.size() > 1) {
    summary->warnings.push_back(
        fmt::format("the block split into {} models; the largest is in sparse/",
                    models.size()));
  }
  if (!summary->unregistered.empty()) {
    summary->warnings.push_back(
        fmt::format("{} images not oriented (see unregistered)",
                    summary->unregistered.size()));
  }
}

// Stage 3: the largest model put in the GNSS priors' frame by a similarity
// (the global mapper's is there already: only its fit is measured).
void GeoreferenceLargest(const MapStageOptions& options, Reconstruction* model,
                         MapSummary* summary) {
  GeoreferenceResult& fit = summary->georeference;
  if (summary->mapper_kind == "global") {
    fit = FitToPriors(options.georeference, *model);
    ResolveRollAboutPriorLine(options.georeference, model, &fit);
    summary->georeferenced = true;
  } else {
    fit = GeoreferenceToPriors(options.georeference, model);
    summary->georeferenced = fit.ok;
    if (!fit.ok && fit.images_with_priors > 0) {
      summary->warnings.push_back(
          fmt::format("GNSS priors could not be fitted{}; the model stays in "
                      "its own frame",
                      fit.failure.empty() ? "" : ": " + fit.failure));
    }
  }
  if (!fit.roll_from.empty()) {
    summary->warnings.push_back(fmt::format(
        "the GNSS priors lie on a line (a corridor) and fix no turn about "
        "it: turned {:.2f} deg about it by the {}",
        fit.roll_deg, fit.roll_from));
  }
}

// With --rig-constraints, an adjustment of the model keeps its rig.
void UseRig(const MapStageOptions& options, Reconstruction* model,
            BundleAdjustmentOptions* ba) {
  if (!options.rig_constraints) return;
  model->EstimateCamFromRig();
  ba->rig_constraints = true;
  ba->refine_cam_from_rig = options.refine_cam_from_rig;
}

// Stage 4: every image of the largest model adjusted with its GNSS prior.
void AdjustWithGnss(const MapStageOptions& options, Reconstruction* model,
                    MapSummary* summary) {
  BundleAdjustmentOptions ba = options.mapper.ba;
  UseRig(options, model, &ba);
  ba.use_position_priors = true;
  ba.num_threads = options.num_threads;
  BundleAdjustmentConfig config;
  for (const int64_t id : model->RegisteredImageIds()) {
    config.variable_images.insert(id);
  }
  config.refine_intrinsics = true;
  summary->gnss_ba =
      BundleAdjustWithSelfCalibration(options.mapper.calibration, ba, config,
                                      model, &summary->mapper.calibration);
  model->FilterPoints(options.mapper.filter_max_error_px,
                      options.mapper.filter_min_tri_angle_deg);
  spdlog::info("map: GNSS BA {}", summary->gnss_ba.BriefReport());
}

// Stage 4b: the absolute adjustment with the ground control points.
void AdjustWithControl(const MapInput& input, const MapStageOptions& options,
                       const std::vector<GroundControlPoint>& gcps,
                       Reconstruction* model, MapSummary* summary) {
  GroundControlOptions gcp_options = options.ground_control;
  gcp_options.ba = options.mapper.ba;
  gcp_options.calibration = options.mapper.calibration;
  gcp_options.ba.num_threads = options.num_threads;
  // With GNSS in the same ENU frame the priors stay in the adjustment.
  const bool same_frame =
      summary->georeferenced &&
      (input.enu_origin_lat_lon.has_value() || summary->colmap_gps_priors);
  gcp_options.ba.use_position_priors = same_frame;
  UseRig(options, model, &gcp_options.ba);
  summary->ground_control = AdjustWithGroundControl(
      gcp_options, same_frame, gcps, model, &summary->mapper.calibration);
  for (const std::string& w : summary->ground_control.warnings) {
    summary->warnings.push_back(w);
  }
  if (summary->ground_control.adjusted) {
    model->FilterPoints(options.mapper.filter_max_error_px,
                        options.mapper.filter_min_tri_angle_deg);
    summary->georeferenced = true;
  }
}

// Stage 5: the points' colours from the images, when they can be read.
void ColourModels(const std::string& image_folder, int num_threads,
                  std::vector<Reconstruction>* models, MapSummary* summary) {
  std::set<std::string> unread;
  for (Reconstruction& m : *models) {
    ColourPoints(image_folder, num_threads, &m, &unread);
  }
  if (!unread.empty()) {
    summary->warnings.push_back(fmt::format(
        "{} of the oriented images could not be read from {} (e.g. {}): "
        "their points have no colour from them",
        unread.size(), image_folder, *unread.begin()));
  }
}

// Rolling-shutter images whose velocities an adjustment held at zero (past
// what a flight allows): one warning naming them.
void WarnHeldMotions(const Reconstruction& model, MapSummary* summary) {
  for (const int64_t id : model.RegisteredImageIds()) {
    const SfmImage& image = model.images.at(id);
    if (image.motion_held) summary->motion_held.push_back(image.name);
  }
  if (summary->motion_held.empty()) return;
  const std::string warning = fmt::format(
      "rolling shutter: {} image(s) moved faster during the readout than a "
      "flight allows, or off their GNSS track's velocity; their velocities "
      "are held (no turn, the track's velocity or none): {}",
      summary->motion_held.size(), JoinFirst(summary->motion_held, 5));
  summary->warnings.push_back(warning);
}

// Stage 6: the models of this mapping replace the last ones as a whole (a
// full disk leaves those, and no other run's model stays in sparse/1);
// with GCPs the largest also in their CRS.
void ExportModels(const MapInput& input, const MapStageOptions& options,
                  std::vector<Reconstruction>* models, MapSummary* summary) {
  const fs::path out(input.out_folder);
  const std::optional<CameraModelId> preferred =
      ColmapModelFromName(options.colmap_camera_model);  // none for "auto"
  std::set<std::string> oriented;
  for (Reconstruction& m : *models) {
    summary->models.push_back(StatsOf(m));
    for (const int64_t id : m.RegisteredImageIds())
      oriented.insert(m.images.at(id).name);
    if (!preferred) continue;
    for (auto& [id, camera] : m.cameras) {
      camera.colmap_model = static_cast<int>(*preferred);
    }
  }
  // The rules of the images still in a model after the adjustments.
  std::erase_if(summary->mapper.registration, [&](const auto& entry) {
    return !oriented.count(entry.first);
  });
  WriteFolderAtomically((out / "sparse").string(), [&](const std::string& to) {
    for (size_t i = 0; i < models->size(); ++i) {
      const fs::path folder =
          i == 0 ? fs::path(to) : fs::path(to) / std::to_string(i);
      fs::create_directories(folder);
      WriteColmapTextModel((*models)[i], folder.string());
      WriteColmapBinaryModel((*models)[i], folder.string());
      WriteColmapRigsAndFrames((*models)[i], folder.string());
      WriteRollingShutterMotions((*models)[i], folder.string());
      WritePointsPly((*models)[i], (folder / "points.ply").string());
    }
  });
  if (summary->has_gcps && summary->georeferenced && !models->empty()) {
    WriteFolderAtomically(
        (out / "georeferenced").string(), [&](const std::string& to) {
          ExportInCrs(models->front(), *summary->enu_origin_lat_lon,
                      summary->gcp_crs, to);
        });
  }
}

}  // namespace

MapSummary MapDatabase(const MapInput& input, const MapStageOptions& options) {
  options.Check();
  MapSummary summary;
  Timer total;
  auto stage = [&](const std::string& name, Timer& t) {
    StageDone(name, t, &summary);
  };
  if (Database::OpenExisting(input.database_path).NumRows("images") == 0) {
    throw InputError(input.database_path, 0,
                     "holds no images: extract features into it first");
  }
  // 0. Repair; 1. tracks; 2. mapping (again after a repair of images it
  // left out).
  std::vector<GroundControlPoint> gcps;
  std::vector<Reconstruction> models =
      RepairAndMap(input, options, stage, &summary, &gcps);
  WarnAboutModels(models, &summary);
  Reconstruction* largest = models.empty() ? nullptr : &models[0];

  Timer georeference_timer;
  if (largest) GeoreferenceLargest(options, largest, &summary);
  WarnFarFromPriors(summary.georeference, &summary);
  stage("georeference", georeference_timer);
  // The global mapper adjusted with the priors all along; with rig
  // constraints it needs this adjustment still.
  Timer gnss_timer;
  if (summary.georeferenced && options.gnss_bundle_adjustment &&
      (summary.mapper_kind != "global" || options.rig_constraints)) {
    AdjustWithGnss(options, largest, &summary);
  }
  stage("gnss_ba", gnss_timer);
  Timer control_timer;
  if (summary.has_gcps && largest) {
    AdjustWithControl(input, options, gcps, largest, &summary);
  }
  stage("ground_control", control_timer);

  for (const std::string& event : summary.mapper.calibration.events) {
    summary.warnings.push_back("self-calibration: " + event);
  }
  if (largest) {
    summary.cameras = CameraReportsOf(*largest, summary.mapper.calibration);
    WarnHeldMotions(*largest, &summary);
  }
  Timer colour_timer;
  if (!input.image_folder.empty()) {
    ColourModels(input.image_folder, options.num_threads, &models, &summary);
  }
  stage("colours", colour_timer);
  Timer export_timer;
  ExportModels(input, options, &models, &summary);
  stage("export", export_timer);
  if (!input.truth.empty() && largest) {
    try {
      summary.ground_truth = ComparePoses(input.truth, PoseSamplesOf(*largest));
    } catch (const std::invalid_argument& e) {
      summary.warnings.push_back(std::string("ground truth: ") + e.what());
    }
  }
  summary.timings_s.push_back({"total", total.ElapsedSeconds()});
  WriteFileAtomically((fs::path(input.out_folder) / "summary.json").string(),
                      MapSummaryToJson(summary));
  return summary;
}

// summary.json's objects, one to_json a type (found by nlohmann's
// serializer through argument-dependent lookup, so in this namespace).
using Json = nlohmann::ordered_json;

void to_json(Json& j, const WeakImage& w) {
  j = {{"image", w.name},
       {"verified_pairs", w.verified_pairs},
       {"failed_pairs", w.failed_pairs},
       {"multiview_features", w.multiview_features},
       {"reason", w.reason}};
}

void to_json(Json& j, const RepairedPair& p) {
  j = {{"image1", p.name1},
       {"image2", p.name2},
       {"weight", p.weight},
       {"for_image", p.image.empty() ? Json(nullptr) : Json(p.image)},
       {"verified", p.verified},
       {"inliers", p.inliers}};
}

namespace {

// The first 1000 of a list (a summary stays readable on a huge block).
template <typename T>
Json FirstThousand(const std::vector<T>& list) {
  Json out = Json::array();
  for (const T& item : list) {
    if (out.size() >= 1000) break;
    out.push_back(item);
  }
  return out;
}

}  // namespace

void to_json(Json& j, const RepairSummary& r) {
  j = {{"ran", r.ran},
       {"pairs_before", r.pairs_before},
       {"pairs_reused", r.pairs_reused},
       {"budget", r.budget},
       {"candidates", r.candidates},
       {"rounds", r.rounds},
       {"weak_images", r.weak_images.size()},
       {"still_weak", r.still_weak},
       {"pairs_added", r.pairs_added},
       {"unoriented", r.unoriented},
       {"remapped", r.remapped},
       {"time_s", r.time_s},
       {"weak", FirstThousand(r.weak_images)},
       {"pairs", r.pairs}};
}

// Inside Ceres, summed over the mapper's adjustments of one kind.
void to_json(Json& j, const BundleAdjustmentTimes& t) {
  j = {{"setup_s", t.setup_s},
       {"evaluation_s", t.evaluation_s},
       {"linear_solver_s", t.linear_solver_s},
       {"linear_solver_iterations", t.linear_solver_iterations}};
}

void to_json(Json& j, const MapperSummary& m) {
  j = {{"local_ba_runs", m.local_ba_runs},
       {"global_ba_runs", m.global_ba_runs},
       {"init_s", m.init_s},
       {"registration_s", m.registration_s},
       {"triangulation_s", m.triangulation_s},
       {"local_ba_s", m.local_ba_s},
       {"global_ba_s", m.global_ba_s},
       {"local_ba", m.local_ba_times},
       {"global_ba", m.global_ba_times}};
}

// Per rule the images it accepted, and per image its rule and counts (with
// the agreement with its priors for rule "priors").
Json RegistrationToJson(const std::map<std::string, ImageRegistration>& r) {
  Json rules = Json::object(), images = Json::object();
  for (const auto& [name, how] : r) {
    rules[how.rule] = rules.value(how.rule, 0) + 1;
    Json image = {{"rule", how.rule}, {"inliers", how.inliers}};
    if (how.correspondences > 0) image["correspondences"] = how.correspondences;
    if (how.rule == "priors") {
      image["center_error_m"] = how.agreement.center_error_m;
      image["center_sigmas"] = how.agreement.center_sigmas;
      if (how.agreement.rotation_error_deg >= 0)
        image["rotation_error_deg"] = how.agreement.rotation_error_deg;
    }
    images[name] = image;
  }
  return {{"rules", rules}, {"images", images}};
}

void to_json(Json& j, const GlobalMapperReport::DroppedPair& d) {
  j = {{"image1", d.image1},
       {"image2", d.image2},
       {"residual_deg", d.residual_deg},
       {"bridge", d.bridge}};
}

void to_json(Json& j, const GlobalPositioningSummary& p) {
  j = {{"images", p.images},
       {"images_with_prior", p.images_with_prior},
       {"tracks", p.tracks},
       {"rays", p.observations},
       {"initial_rms_deg", p.initial_rms_deg},
       {"final_rms_deg", p.final_rms_deg},
       {"iterations", p.iterations}};
}

void to_json(Json& j, const GlobalMapperReport& g) {
  Json rejected = Json::array();
  for (const auto& [image, deg] : g.rejected_attitude_priors) {
    rejected.push_back({{"image", image}, {"angle_deg", deg}});
  }
  j = {{"pairs", g.pairs},
       {"relative_poses", g.relative_poses},
       {"relative_poses_from_prior", g.relative_poses_from_prior},
       {"rotations_from_priors", g.rotations_from_priors},
       {"frame_pairs", g.frame_pairs},
       {"frame_rms_deg", g.frame_rms_deg},
       {"rotation_averaging_rounds", g.rotation_averaging_rounds},
       {"rotation_rms_residual_deg", g.rotation_rms_residual_deg},
       {"relative_rotation_sigma_deg", g.relative_rotation_sigma_deg},
       {"pairs_readmitted", g.pairs_readmitted},
       {"pairs_dropped", g.dropped_pairs.size()},
       {"dropped", FirstThousand(g.dropped_pairs)},
       {"components", g.components},
       {"images_from_prior", g.images_from_prior},
       {"attitude_priors_rejected", rejected},
       {"positioning", g.positioning},
       {"ba_rounds", g.ba_rounds},
       {"images_reregistered", g.images_reregistered},
       {"images_strained", g.images_strained},
       {"strained_neighbours", g.strained_neighbours},
       {"relative_pose_s", g.relative_pose_s},
       {"rotation_averaging_s", g.rotation_averaging_s},
       {"positioning_s", g.positioning_s},
       {"triangulation_s", g.triangulation_s},
       {"ba_s", g.ba_s}};
}

void to_json(Json& j, const ModelStats& m) {
  j = {{"images", m.images},
       {"points", m.points},
       {"observations", m.observations},
       {"reprojection_rmse_px", m.reprojection_rmse_px}};
}

void to_json(Json& j, const CameraReport& r) {
  const SfmCamera& camera = r.camera;
  const CameraIntrinsics &k = camera.intrinsics, &prior = camera.prior;
  const bool known = camera.focal_known && prior.focal_px > 0;
  using Status = CameraCalibrationState::Status;
  j = {
      {"camera_id", camera.camera_id},
      {"self_calibration", CalibrationStatusName(r.calibration.status)},
      {"focal_px", k.focal_px},
      {"prior_focal_px", known ? Json(prior.focal_px) : nullptr},
      {"focal_change", known ? Json(k.focal_px / prior.focal_px - 1) : nullptr},
      {"principal_point_px", {k.cx, k.cy}},
      {"radial", {k.k1, k.k2, k.k3}},
      {"prior_radial", {prior.k1, prior.k2, prior.k3}},
      {"tangential", {k.p1, k.p2}},
      {"held", r.calibration.status == Status::kHeld ||
                   r.calibration.status == Status::kFocalHeld}};
  if (!r.calibration.reason.empty()) j["reason"] = r.calibration.reason;
  if (camera.RollingShutter()) {
    j["readout_ms"] = 1000 * camera.readout_s;
    j["readout_source"] = camera.readout_source;
  }
  if (r.calibration.wanted_focal_px > 0) {
    j["wanted_focal_px"] = r.calibration.wanted_focal_px;
    j["rmse_refined_px"] = r.calibration.rmse_refined_px;
    j["rmse_held_px"] = r.calibration.rmse_held_px;
  }
}

// The fit of the model to the GNSS priors ("gnss").
void to_json(Json& j, const GeoreferenceResult& g) {
  Json outliers = Json::array();
  for (const auto& [image, metres] : g.outliers) {
    if (outliers.size() >= 1000) break;
    outliers.push_back({{"image", image}, {"distance_m", metres}});
  }
  j = {{"images_with_priors", g.images_with_priors},
       {"inliers", g.inliers},
       {"similarity_rmse_m", g.rmse_m},
       {"scale", g.world_from_model.scale},
       {"outliers", outliers}};
  if (!g.failure.empty()) j["failure"] = g.failure;
  if (!g.roll_from.empty()) {
    j["roll_about_line"] = {{"deg", g.roll_deg}, {"from", g.roll_from}};
  }
}

namespace {

std::vector<double> Xyz(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}

}  // namespace

void to_json(Json& j, const GcpResidual& r) {
  j = {{"name", r.name},
       {"role", r.check ? "check" : "control"},
       {"observations", r.observations},
       {"measured", r.measured},
       {"position_enu_m", Xyz(r.known)}};
  if (r.measured) j["residual_m"] = Xyz(r.residual);
}

void to_json(Json& j, const GroundControlReport& g) {
  j = {{"control_rmse_m", Xyz(g.control_rmse_m)},
       {"check_rmse_m", Xyz(g.check_rmse_m)},
       {"control_used", g.control_used},
       {"check_used", g.check_used},
       {"adjusted", g.adjusted},
       {"rolled_back", g.rolled_back},
       {"gnss_spread_sigmas",
        {g.gnss_spread_sigmas.first, g.gnss_spread_sigmas.second}},
       {"points", g.residuals}};
}

void to_json(Json& j, const PoseComparison& g) {
  j = {{"position_rmse_m", g.position_rmse},
       {"rotation_rmse_deg", g.rotation_rmse_deg},
       {"position_max_m", g.position_max},
       {"rotation_max_deg", g.rotation_max_deg},
       {"images", g.common_images}};
}

std::string MapSummaryToJson(const MapSummary& s) {
  Json j;
  const ModelStats best = s.models.empty() ? ModelStats{} : s.models[0];
  j["images_total"] = s.images_total;
  j["images_oriented"] = best.images;
  j["points"] = best.points;
  j["observations"] = best.observations;
  j["mean_track_length"] = best.mean_track_length;
  j["reprojection_rmse_px"] = best.reprojection_rmse_px;
  j["pairs_selected"] = s.pairs_selected;
  j["pairs_verified"] = s.pairs_verified;
  j["backend"] = s.backend;
  Json timings = Json::object();
  for (const auto& [name, seconds] : s.timings_s) timings[name] = seconds;
  j["timings_s"] = timings;
  j["tracks"] = s.tracks;
  j["mapper_kind"] = s.mapper_kind;
  if (s.mapper_kind == "global") j["global_mapper"] = s.global;
  j["mapper"] = s.mapper;
  j["models"] = s.models;
  j["calibration"] = s.cameras;
  j["rolling_shutter"] = {{"mode", s.rolling_shutter},
                          {"motion_held", s.motion_held},
                          {"track_velocities", s.track_velocities}};
  j["pairs_repaired"] = s.repair.pairs.size();
  j["repair"] = s.repair;
  j["unregistered"] = s.unregistered;
  j["registration"] = RegistrationToJson(s.mapper.registration);
  j["georeferenced"] = s.georeferenced;
  if (s.georeference.images_with_priors > 0) j["gnss"] = s.georeference;
  if (s.has_gcps) j["gcp"] = s.ground_control;
  if (s.colmap_gps_priors) j["prior_positions"] = "colmap_gps_converted";
  if (s.enu_origin_lat_lon) {
    j["enu_origin_lat_lon"] = {s.enu_origin_lat_lon->x(),
                               s.enu_origin_lat_lon->y()};
  }
  if (s.ground_truth) j["gt"] = *s.ground_truth;
  j["warnings"] = s.warnings;
  return JsonText(j) + "\n";
}

}  // namespace obsfm
