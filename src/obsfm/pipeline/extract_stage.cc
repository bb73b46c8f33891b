#include "obsfm/pipeline/extract_stage.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>

#include "obsfm/cluster/coordinator.h"
#include "obsfm/geometry/geodetic.h"
#include "obsfm/image/image_file.h"
#include "obsfm/io/database.h"
#include "obsfm/pipeline/colmap_frames.h"
#include "obsfm/util/error.h"
#include "obsfm/util/logging.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/threading.h"
#include "obsfm/util/timer.h"
#include "obsfm/util/work_queue.h"

namespace fs = std::filesystem;

namespace obsfm {
namespace {

// What the database needs of one image.
struct ImageJob {
  std::string name;
  int camera = 0;  // rig camera index
  std::optional<CameraPose> pose;
  int exposure = -1;  // images of one rig exposure share it
  // GNSS sigmas (xy, xy, z, metres), when the POS file gives both.
  std::optional<Eigen::Vector3d> sigma;
};

// The camera row: the simplest COLMAP model that holds the intrinsics, or
// the one asked for (which must hold them).
DbCamera ToDbCamera(const RigCamera& camera, bool known_focal,
                    const std::string& model_name) {
  const CameraIntrinsics& in = camera.intrinsics;
  const CameraModelId model = model_name == "auto"
                                  ? SimplestColmapModel(in)
                                  : *ColmapModelFromName(model_name);
  DbCamera db;
  db.model = static_cast<int>(model);
  db.width = in.width;
  db.height = in.height;
  db.params = ColmapParams(model, in);
  db.prior_focal_length = known_focal;
  return db;
}

// A database of another flight with the same file names held its features
// for these images: refused before anything is written (which files a
// feature set came from is recorded when it is extracted).
void RefuseOtherFilesUnderOurNames(const Database& db,
                                   const std::string& database_path,
                                   const std::string& folder,
                                   const std::vector<ImageJob>& jobs) {
  std::vector<std::string> other;
  for (const ImageJob& job : jobs) {
    const auto row = db.ReadImage(job.name);
    if (!row || !db.HasKeypoints(row->image_id)) continue;
    const std::string recorded = db.ReadImageFingerprint(job.name);
    if (!recorded.empty() &&
        recorded !=
            ImageFileFingerprint((fs::path(folder) / job.name).string())) {
      other.push_back(job.name);
    }
  }
  if (other.empty()) return;
  throw InputError(
      database_path, 0,
      fmt::format("holds the features of other files under these names ({}; "
                  "another flight's database?): give a new --database",
                  JoinFirst(other, 3)));
}

// The id of an equal camera row, or a new one.
int64_t FindOrWriteCamera(Database& db, const std::vector<DbCamera>& existing,
                          const DbCamera& camera) {
  for (const DbCamera& c : existing) {
    if (c.model == camera.model && c.width == camera.width &&
        c.height == camera.height && c.params == camera.params) {
      return c.camera_id;
    }
  }
  return db.WriteCamera(camera);
}

}  // namespace

int ThreadsWithinMemory(int threads, size_t bytes_per_image,
                        size_t budget_bytes) {
  if (bytes_per_image == 0) return std::max(1, threads);
  const size_t fit = budget_bytes / bytes_per_image;
  return static_cast<int>(std::clamp<size_t>(fit, 1, std::max(1, threads)));
}

void ExtractionOptions::Check() const {
  sift.Check();
  if (num_threads < 0) throw std::invalid_argument("num_threads must be >= 0");
  if (colmap_camera_model != "auto" &&
      !ColmapModelFromName(colmap_camera_model)) {
    throw std::invalid_argument("colmap_camera_model must be auto or one of " +
                                Join(ColmapModelNames(), ", ") + " (not \"" +
                                EchoText(colmap_camera_model, 40) + "\")");
  }
}

std::string ExtractionSettings(const ExtractionOptions& e,
                               const ImageReadOptions& image) {
  const SiftExtractionOptions& f = e.sift;
  return fmt::format(
      "max_image_size {} max_features {} first_octave {} octaves {} "
      "levels {} peak {} edge {} orientations {} upright {} root_sift {} "
      "camera_model {} max_pixels {}",
      f.max_image_size, f.max_num_features, f.first_octave, f.num_octaves,
      f.octave_resolution, f.peak_threshold, f.edge_threshold,
      f.max_num_orientations, f.upright, f.root_sift, e.colmap_camera_model,
      image.max_pixels);
}

namespace {

constexpr char kSettingsKey[] = "extraction_settings";

// Features of other settings are not added to a database's: refused, with
// both, before anything is written (a database without features, or one
// COLMAP wrote, takes these).
void RefuseOtherSettings(Database& db, const std::string& path,
                         const std::string& settings) {
  const std::optional<std::string> recorded = db.ReadInfo(kSettingsKey);
  if (recorded && *recorded != settings && db.NumRows("keypoints") > 0) {
    throw InputError(
        path, 0,
        fmt::format("its features were extracted with other settings ({}): "
                    "give a new database, or the same settings",
                    EchoText(SettingsDifference(*recorded, settings), 300)));
  }
  db.WriteInfo(kSettingsKey, settings);
}

}  // namespace

namespace {

// The images to extract, their cameras and prior poses, read and checked
// before the database is touched.
struct ImagePlan {
  Rig rig;
  std::vector<ImageJob> jobs;
  // A rig file states the focal length; EXIF only for the cameras whose
  // images have plausible focal tags (one untagged image of another camera
  // does not make them unknown).
  std::map<std::string, bool> focal_known_of;
  // The ENU frame's origin (latitude, longitude; height 0, as the map
  // stage reads it) of geodetic priors: 4.x's pose priors are in WGS84.
  std::optional<Eigen::Vector2d> enu_origin;

  void Take(const PriorBlock& block) {
    rig = block.rig;
    if (block.enu)
      enu_origin = Eigen::Vector2d(block.enu->lat0(), block.enu->lon0());
    for (const ImagePrior& image : block.images) {
      std::optional<Eigen::Vector3d> sigma;
      if (image.sigma_xy && image.sigma_z) {
        sigma =
            Eigen::Vector3d(*image.sigma_xy, *image.sigma_xy, *image.sigma_z);
      }
      jobs.push_back(
          {image.name, image.camera, image.pose, image.exposure, sigma});
    }
  }
};

// The plan from the EXIF of the image folder (no POS file); images whose
// EXIF cannot be read are `skipped`.
ImagePlan PlanFromExif(const PriorsInput& input, ExtractionSummary* summary) {
  ImagePlan plan;
  const ExifBlock exif =
      ReadExifBlock(input.image_folder,
                    {input.options.num_threads, false, input.options.image});
  for (const auto& [path, why] : exif.unreadable) {
    summary->skipped.emplace_back(fs::path(path).filename().string(), why);
  }
  if (input.rig_path.empty()) {
    for (size_t i = 0; i < exif.metadata.size(); ++i) {
      auto [it, fresh] =
          plan.focal_known_of.try_emplace(exif.pos.records[i].camera, true);
      it->second =
          it->second && KnownFocalFromExif(exif.metadata[i]).has_value();
    }
  }
  if (exif.has_gps) {
    plan.Take(PriorsFromExif(exif, input));
    return plan;
  }
  summary->no_priors_reason = exif.no_gps_reason;
  plan.rig = input.rig_path.empty() ? exif.rig : ReadRigFile(input.rig_path);
  std::vector<std::pair<std::string, int>> cameras;
  for (const PosRecord& r : exif.pos.records) {
    const int camera = plan.rig.FindCamera(r.camera);
    plan.jobs.push_back(
        {r.image, camera >= 0 ? camera : 0, std::nullopt, -1, std::nullopt});
    cameras.emplace_back(r.image, plan.jobs.back().camera);
  }
  if (!input.rig_path.empty()) CheckRigImageSizes(plan.rig, cameras, input);
  return plan;
}

// One camera row a rig camera, decided before the database is touched: a
// model that cannot hold a camera is refused with nothing written.
std::vector<DbCamera> CameraRows(const ImagePlan& plan,
                                 const std::string& model_name) {
  std::vector<DbCamera> rows;
  for (const RigCamera& camera : plan.rig.cameras) {
    const auto known = plan.focal_known_of.find(camera.id);
    rows.push_back(
        ToDbCamera(camera, known == plan.focal_known_of.end() || known->second,
                   model_name));
  }
  return rows;
}

// A job's image row: its prior pose where the schema keeps it (4.x: the
// position in WGS84 when the priors are geodetic, `enu` their frame, with
// the POS sigmas).
DbImage ImageRow(const ImageJob& job, const Database& db, int64_t camera_id,
                 const std::optional<LocalEnuFrame>& enu) {
  DbImage image;
  image.name = job.name;
  image.camera_id = camera_id;
  if (!job.pose) return image;
  const Eigen::Quaterniond q(job.pose->cam_from_world);
  image.prior_q = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
  image.prior_t = job.pose->center;
  if (db.layout().image_prior_columns) return image;
  image.prior_frame = PriorPositionFrame::kCartesian;
  if (enu) {
    image.prior_t = enu->ToGeodetic(image.prior_t);
    image.prior_frame = PriorPositionFrame::kWgs84;
  }
  if (job.sigma) image.prior_covariance = job.sigma->cwiseAbs2().asDiagonal();
  return image;
}

// The image rows, in one transaction: images already in the database (one
// COLMAP made, a resumed run) keep theirs, and a camera row is written only
// for images written now (no camera that no image uses); in a database of
// frames (COLMAP 4) the new images' rigs and frames too. Returns each job's
// image id.
std::vector<int64_t> WriteImageRows(Database& db, const ImagePlan& plan,
                                    const std::vector<DbCamera>& camera_rows,
                                    ExtractionSummary* summary) {
  const Rig& rig = plan.rig;
  const std::vector<ImageJob>& jobs = plan.jobs;
  std::vector<int64_t> image_ids(jobs.size());
  DatabaseTransaction transaction(db);
  const std::vector<DbCamera> existing = db.ReadCameras();
  std::vector<int64_t> camera_ids(camera_rows.size(), -1);
  auto camera_id = [&](int camera) {
    if (camera_ids[camera] < 0) {
      camera_ids[camera] = FindOrWriteCamera(db, existing, camera_rows[camera]);
      const RigCamera& rig_camera = rig.cameras[camera];
      if (rig_camera.readout_s > 0) {
        db.WriteCameraReadout(camera_ids[camera], {rig_camera.readout_s,
                                                   rig_camera.readout_source});
      }
    }
    return camera_ids[camera];
  };
  std::map<std::string, int64_t> stored;
  for (const DbImage& row : db.ReadImages()) stored[row.name] = row.image_id;
  std::optional<LocalEnuFrame> enu;
  if (plan.enu_origin && !db.layout().image_prior_columns)
    enu.emplace(plan.enu_origin->x(), plan.enu_origin->y(), 0.0);
  std::vector<FrameImage> written;
  for (size_t i = 0; i < jobs.size(); ++i) {
    if (const auto row = stored.find(jobs[i].name); row != stored.end()) {
      image_ids[i] = row->second;
      continue;
    }
    const DbImage image = ImageRow(jobs[i], db, camera_id(jobs[i].camera), enu);
    if (jobs[i].pose) ++summary->priors_written;
    image_ids[i] = db.WriteImage(image);
    written.push_back({image_ids[i], jobs[i].camera, jobs[i].exposure});
  }
  if (!written.empty() && db.UsesFrames())
    WriteRigsAndFrames(db, rig, camera_ids, written);
  transaction.Commit();
  return image_ids;
}

// The jobs whose images have no features yet.
std::vector<size_t> ImagesWithoutFeatures(const Database& db,
                                          const std::vector<int64_t>& image_ids,
                                          ExtractionSummary* summary) {
  std::vector<size_t> todo;
  for (size_t i = 0; i < image_ids.size(); ++i) {
    if (db.HasKeypoints(image_ids[i]) && db.HasDescriptors(image_ids[i])) {
      ++summary->images_already_done;
    } else {
      todo.push_back(i);
    }
  }
  if (summary->images_already_done > 0) {
    spdlog::info("extract: {} of {} images already have features",
                 summary->images_already_done, image_ids.size());
  }
  return todo;
}

// The largest camera's SIFT memory estimate.
size_t SiftBytesPerImage(const Rig& rig, const SiftExtractionOptions& sift) {
  size_t bytes = 0;
  for (const RigCamera& camera : rig.cameras) {
    bytes = std::max(bytes, EstimateSiftBytes(camera.intrinsics.width,
                                              camera.intrinsics.height, sift));
  }
  return bytes;
}

// Images extracted here at once: the threads asked for, fewer when their
// SIFT memory would pass the budget.
int LocalExtractionThreads(const ExtractionOptions& options, size_t images,
                           size_t bytes_per_image) {
  const size_t budget = options.memory_budget_bytes > 0
                            ? options.memory_budget_bytes
                            : PhysicalMemoryBytes() / 2;
  const int wanted = std::min<int>(ResolveNumThreads(options.num_threads),
                                   std::max<size_t>(1, images));
  const int threads = ThreadsWithinMemory(wanted, bytes_per_image, budget);
  if (threads < wanted) {
    spdlog::info(
        "extract: {} images at once, not {}: about {} MB each within {} MB",
        threads, wanted, bytes_per_image >> 20, budget >> 20);
  }
  return threads;
}

// Writes one image's result: its features in one transaction, or the reason
// it was skipped (with a warning naming the file).
void CommitExtracted(Database& db, const ImageJob& job, int64_t image_id,
                     const std::string& path, const ExtractedImage& e,
                     ExtractionSummary* summary) {
  if (!e.skip.empty()) {
    WarnOnce(SkippedImageMessage(path, e.skip));
    summary->skipped.emplace_back(job.name, e.skip);
    db.WriteSkippedImage(job.name, e.skip);
    return;
  }
  DatabaseTransaction transaction(db);
  db.ClearSkippedImage(job.name);
  db.WriteKeypoints(image_id, e.keypoints);
  db.WriteDescriptors(image_id, e.descriptors);
  db.WriteImageFingerprint(job.name, e.fingerprint);
  db.WriteImageBackend(
      job.name, e.cpu_fallback ? "cpu fallback" : BackendName(e.backend));
  if (summary->backend.empty()) summary->backend = e.extractor_backend;
  transaction.Commit();
  summary->features += e.keypoints.size();
  ++summary->images_extracted;
  ++summary->images_by_backend[BackendName(e.backend)];
  if (e.cpu_fallback) summary->cpu_fallback.push_back(job.name);
}

}  // namespace

ExtractionSummary ExtractFeatures(const PriorsInput& input,
                                  const std::string& database_path,
                                  const ExtractionOptions& options) {
  Timer timer;
  options.Check();
  if (input.image_folder.empty()) throw InputError("extract needs --images");
  // A distributed run's extractors are the workers'.
  const auto extractor =
      options.workers ? nullptr : FeatureExtractor::Create(options.sift);
  ExtractionSummary summary;
  if (extractor) summary.backend = BackendName(extractor->backend());

  ImagePlan plan;
  if (!input.pos_path.empty()) {
    plan.Take(LoadPriors(input));
  } else {
    plan = PlanFromExif(input, &summary);
  }
  const std::vector<ImageJob>& jobs = plan.jobs;
  summary.priors = !jobs.empty() && jobs.front().pose.has_value();
  summary.images_total = jobs.size();
  const std::vector<DbCamera> camera_rows =
      CameraRows(plan, options.colmap_camera_model);

  Database db = Database::Open(database_path, options.database_schema);
  RefuseOtherFilesUnderOurNames(db, database_path, input.image_folder, jobs);
  RefuseOtherSettings(db, database_path,
                      ExtractionSettings(options, input.options.image));
  const std::vector<int64_t> image_ids =
      WriteImageRows(db, plan, camera_rows, &summary);
  const std::vector<size_t> todo =
      ImagesWithoutFeatures(db, image_ids, &summary);

  auto expected = [&](const ImageJob& job) {
    const RigCamera& camera = plan.rig.cameras[job.camera];
    return ExpectedCamera{camera.id, camera.intrinsics.width,
                          camera.intrinsics.height};
  };
  auto path_of = [&](const ImageJob& job) {
    return (fs::path(input.image_folder) / job.name).string();
  };
  // Each image is committed here, as it arrives, in one transaction.
  size_t done = 0;
  auto commit = [&](size_t k, ExtractedImage& e) {
    const ImageJob& job = jobs[todo[k]];
    ++done;
    CommitExtracted(db, job, image_ids[todo[k]], path_of(job), e, &summary);
    if (e.skip.empty()) {
      spdlog::info("extract: [{}/{}] {}: {} features", done, todo.size(),
                   job.name, e.keypoints.size());
    }
    if (options.progress) options.progress(done, todo.size());
  };
  const size_t bytes_per_image = SiftBytesPerImage(plan.rig, options.sift);
  if (options.workers) {
    std::vector<ExtractTask> tasks;
    for (const size_t i : todo) {
      // Absolute: a worker on another node may start elsewhere.
      tasks.push_back(
          {fs::absolute(path_of(jobs[i])).string(), expected(jobs[i])});
    }
    summary.cluster =
        ExtractOnWorkers(*options.workers, tasks, bytes_per_image, commit);
    spdlog::info(
        "extract: {}",
        DescribeTraffic(summary.cluster, summary.images_extracted, "image"));
  } else {
    WorkQueue(LocalExtractionThreads(options, todo.size(), bytes_per_image))
        .Run<ExtractedImage>(
            todo.size(),
            [&](size_t k) {
              const ImageJob& job = jobs[todo[k]];
              return ExtractImage(*extractor, path_of(job), input.options.image,
                                  expected(job));
            },
            commit);
  }
  summary.time_s = timer.ElapsedSeconds();
  return summary;
}

}  // namespace obsfm
