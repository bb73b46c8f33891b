#include "obsfm/synthetic/synthetic_block.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <stdexcept>

#include "obsfm/geometry/rotation.h"
#include "obsfm/priors/gcp_reader.h"
#include "obsfm/priors/image_priors.h"
#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"
#include "obsfm/util/threading.h"
#include "obsfm/util/timer.h"

namespace fs = std::filesystem;

namespace obsfm {
namespace {

constexpr char kSettingsFile[] = "render_settings.txt";

RigCamera MakeCamera(const SyntheticBlockOptions& o, const std::string& id,
                     double focal_mm, double pitch, double roll, double k1,
                     double k2, double k3 = 0.0) {
  RigCamera c;
  c.id = id;
  c.intrinsics.width = o.image_width;
  c.intrinsics.height = o.image_height;
  c.intrinsics.focal_px = focal_mm / o.sensor_width_mm * o.image_width;
  c.intrinsics.cx = o.image_width / 2.0;
  c.intrinsics.cy = o.image_height / 2.0;
  c.intrinsics.k1 = k1;
  c.intrinsics.k2 = k2;
  c.intrinsics.k3 = k3;
  c.mount.pitch = pitch;
  c.mount.roll = roll;
  c.image_pattern = "*_" + id + ".jpg";
  return c;
}

struct GcpSite {
  std::string name;
  Eigen::Vector3d enu;
  bool control = true;
};

Rig SyntheticRigCameras(const SyntheticBlockOptions& o) {
  Rig rig;
  const double a = o.oblique_angle_deg;
  const RigCamera nadir = MakeCamera(o, "N", o.nadir_focal_mm, 0, 0, o.nadir_k1,
                                     o.nadir_k2, o.nadir_k3);
  rig.ground_elevation = o.ground_elevation_m;
  if (o.nadir_only) {
    rig.cameras = {nadir};
    return rig;
  }
  rig.cameras = {
      nadir,
      MakeCamera(o, "F", o.oblique_focal_mm, a, 0, o.oblique_k1, o.oblique_k2),
      MakeCamera(o, "B", o.oblique_focal_mm, -a, 0, o.oblique_k1, o.oblique_k2),
      MakeCamera(o, "L", o.oblique_focal_mm, 0, -a, o.oblique_k1, o.oblique_k2),
      MakeCamera(o, "R", o.oblique_focal_mm, 0, a, o.oblique_k1, o.oblique_k2)};
  return rig;
}

}  // namespace

void SyntheticBlockOptions::Check() const {
  if (image_width < 64 || image_height < 64 || image_width > 8000 ||
      image_height > 8000) {
    throw std::invalid_argument(
        "image width and height must lie in [64, 8000] pixels");
  }
  if (!(nadir_focal_mm > 0) || !(oblique_focal_mm > 0) ||
      !(sensor_width_mm > 0)) {
    throw std::invalid_argument("focal lengths and sensor width must be > 0");
  }
  if (!(oblique_angle_deg >= 0 && oblique_angle_deg < 80)) {
    throw std::invalid_argument("oblique_angle_deg must lie in [0, 80)");
  }
  if (strips < 1 || strips > 100 || exposures_per_strip < 1 ||
      exposures_per_strip > 1000) {
    throw std::invalid_argument(
        "strips must lie in [1, 100] and exposures_per_strip in [1, 1000]");
  }
  if (gcp_count < 0 || gcp_control < 0 || !(gcp_pixel_sigma >= 0)) {
    throw std::invalid_argument("GCP counts and sigma must be >= 0");
  }
  if (!(position_jitter_m >= 0) || !(attitude_wobble_deg >= 0) ||
      !(rig_focal_error > -0.9 && rig_focal_error < 10)) {
    throw std::invalid_argument(
        "position_jitter_m and attitude_wobble_deg must be >= 0, "
        "rig_focal_error in (-0.9, 10)");
  }
  if (!(lighting_jitter >= 0) || !(noise_sigma >= 0)) {
    throw std::invalid_argument("lighting_jitter and noise_sigma must be >= 0");
  }
  if (!(readout_ms >= 0 && readout_ms <= 1000 * kMaxReadoutS) ||
      !(ground_speed_m_s >= 0 && ground_speed_m_s <= 100) ||
      !(turn_rate_deg_s >= 0 && turn_rate_deg_s <= 90)) {
    throw std::invalid_argument(
        "readout_ms must lie in [0, 1000], ground_speed_m_s in [0, 100] and "
        "turn_rate_deg_s in [0, 90]");
  }
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    throw std::invalid_argument("jpeg_quality must lie in [1, 100]");
  }
  scene.Check();
}

Rig SyntheticRig(const SyntheticBlockOptions& o) {
  Rig rig = SyntheticRigCameras(o);
  for (RigCamera& camera : rig.cameras) {
    camera.readout_s = o.readout_ms / 1000;
    if (camera.readout_s > 0) camera.readout_source = "rig";
  }
  return rig;
}

namespace {

SyntheticBlock BlockPaths(const std::string& folder) {
  SyntheticBlock block;
  block.folder = folder;
  block.images = (fs::path(folder) / "images").string();
  block.pos = (fs::path(folder) / "pos.csv").string();
  block.rig = (fs::path(folder) / "rig.json").string();
  block.truth = (fs::path(folder) / "truth.csv").string();
  block.truth_rig = (fs::path(folder) / "truth_rig.json").string();
  if (fs::exists(fs::path(folder) / "truth_motion.csv")) {
    block.truth_motion = (fs::path(folder) / "truth_motion.csv").string();
  }
  return block;
}

}  // namespace

std::string SyntheticBlockSettings(const SyntheticBlockOptions& o) {
  const UrbanSceneOptions& u = o.scene;
  return fmt::format(
             "width {} height {} sensor_mm {} nadir_focal_mm {} "
             "oblique_focal_mm {} "
             "oblique_deg {} nadir_only {} nadir_k {},{},{} oblique_k {},{} "
             "flight_height_m {} strips {} exposures {} overlap {},{} heading "
             "{} "
             "ground_m {} origin {},{} sigma {},{},{} wobble_deg {} jitter_m "
             "{} "
             "rig_focal_error {} rig_distortion {} lighting {} noise {} gcps "
             "{},{},{} "
             "margin_m {} terrain {},{},{},{} buildings {},{},{},{},{},{} "
             "scene_seed "
             "{} jpeg {} seed {}",
             o.image_width, o.image_height, o.sensor_width_mm, o.nadir_focal_mm,
             o.oblique_focal_mm, o.oblique_angle_deg, o.nadir_only, o.nadir_k1,
             o.nadir_k2, o.nadir_k3, o.oblique_k1, o.oblique_k2,
             o.flight_height_m, o.strips, o.exposures_per_strip,
             o.forward_overlap, o.side_overlap, o.strip_heading_deg,
             o.ground_elevation_m, o.origin_lat, o.origin_lon, o.sigma_xy_m,
             o.sigma_z_m, o.sigma_attitude_deg, o.attitude_wobble_deg,
             o.position_jitter_m, o.rig_focal_error, o.rig_distortion,
             o.lighting_jitter, o.noise_sigma, o.gcp_count, o.gcp_control,
             o.gcp_pixel_sigma, o.scene_margin_m, u.ground_elevation,
             u.terrain_cell_m, u.relief_m, u.relief_wavelength_m,
             u.building_spacing_m, u.building_probability,
             u.building_min_size_m, u.building_max_size_m,
             u.building_min_height_m, u.building_max_height_m, u.seed,
             o.jpeg_quality, o.seed) +
         (o.readout_ms > 0
              ? fmt::format(" readout_ms {} speed_m_s {} turn_deg_s {}",
                            o.readout_ms, o.ground_speed_m_s, o.turn_rate_deg_s)
              : std::string());
}

std::optional<SyntheticBlock> ExistingSyntheticBlock(
    const std::string& folder, const SyntheticBlockOptions* expected) {
  SyntheticBlock block = BlockPaths(folder);
  if (!fs::exists(block.truth_rig)) return std::nullopt;
  if (fs::exists(fs::path(folder) / "gcp_list.txt")) {
    block.gcp = (fs::path(folder) / "gcp_list.txt").string();
  }
  block.num_images = static_cast<int>(ReadPosFile(block.truth).records.size());
  if (!expected) return block;
  const SyntheticBlockOptions& options = *expected;
  const fs::path settings = fs::path(folder) / kSettingsFile;
  if (!fs::exists(settings)) {
    throw InputError(folder, 0,
                     "holds a block rendered without a record of its settings "
                     "(" +
                         std::string(kSettingsFile) +
                         "): give another --out, or remove the folder");
  }
  const std::string then(Trim(ReadFileBytes(settings.string())));
  const std::string now = SyntheticBlockSettings(options);
  if (then != now) {
    throw InputError(
        folder, 0,
        fmt::format("holds a block rendered before with other settings ({}): "
                    "give another --out, or remove the folder",
                    SettingsDifference(then, now)));
  }
  return block;
}

namespace {

FlightPlanOptions FlightPlanOf(const SyntheticBlockOptions& options) {
  FlightPlanOptions plan;
  plan.rig = SyntheticRig(options);
  plan.flight_height = options.flight_height_m;
  plan.forward_overlap = options.forward_overlap;
  plan.side_overlap = options.side_overlap;
  plan.strips = options.strips;
  plan.exposures_per_strip = options.exposures_per_strip;
  plan.strip_heading = options.strip_heading_deg;
  plan.ground_elevation = options.ground_elevation_m;
  plan.origin_lat_lon = Eigen::Vector2d(options.origin_lat, options.origin_lon);
  plan.attitude_wobble_deg = options.attitude_wobble_deg;
  plan.position_jitter_m = options.position_jitter_m;
  plan.sigma_xy = options.sigma_xy_m;
  plan.sigma_z = options.sigma_z_m;
  plan.sigma_attitude_deg = options.sigma_attitude_deg;
  // A rolling-shutter block's motion is its flight's: the POS file then
  // has the capture times too.
  if (options.readout_ms > 0) plan.ground_speed_m_s = options.ground_speed_m_s;
  plan.seed = options.seed;
  return plan;
}

// GCP sites on open ground, spread over the nadir coverage.
std::vector<GcpSite> PlaceGcpSites(const PriorBlock& truth,
                                   const UrbanScene& scene,
                                   const SyntheticBlockOptions& options) {
  std::vector<GcpSite> sites;
  if (options.gcp_count <= 0) return sites;
  Box2 nadir = Box2::Empty();
  for (const ImagePrior& image : truth.images) {
    if (image.camera == 0) nadir.Extend(image.footprint.polygon.Envelope());
  }
  std::mt19937_64 rng(options.seed ^ 0x6c9u);
  std::uniform_real_distribution<double> unit(0.1, 0.9);
  for (int tries = 0;
       tries < 2000 && static_cast<int>(sites.size()) < options.gcp_count;
       ++tries) {
    const Eigen::Vector2d xy(nadir.min.x() + unit(rng) * nadir.Width(),
                             nadir.min.y() + unit(rng) * nadir.Height());
    if (!scene.IsOpenGround(xy, 4.0)) continue;
    bool far = true;
    for (const GcpSite& s : sites) {
      far &= (s.enu.head<2>() - xy).norm() > 0.15 * nadir.Width();
    }
    if (!far) continue;
    GcpSite site;
    site.name = fmt::format("gcp{:02d}", sites.size() + 1);
    site.enu = Eigen::Vector3d(xy.x(), xy.y(), scene.TerrainHeight(xy));
    site.control = static_cast<int>(sites.size()) < options.gcp_control;
    sites.push_back(site);
  }
  return sites;
}

// (site, pixel) of each GCP an image sees, by image.
using GcpObservations =
    std::vector<std::vector<std::pair<size_t, Eigen::Vector2d>>>;

// The flight direction at each exposure, horizontal (HeadingsFromTrack:
// not across the turn between strips).
std::map<int, Eigen::Vector3d> FlightDirections(const PriorBlock& truth) {
  std::map<int, Eigen::Vector3d> positions;
  for (const ImagePrior& image : truth.images) {
    positions.emplace(image.exposure, image.gnss_position);
  }
  std::vector<Eigen::Vector3d> track;
  for (const auto& [exposure, p] : positions) track.push_back(p);
  const std::vector<double> headings = HeadingsFromTrack(track);
  std::map<int, Eigen::Vector3d> directions;
  size_t j = 0;
  for (const auto& [exposure, p] : positions) {
    const double h = DegToRad(headings[j++]);
    directions[exposure] = Eigen::Vector3d(std::sin(h), std::cos(h), 0);
  }
  return directions;
}

// Each image's true velocities with a rolling shutter (none without): the
// platform's along its strip and its turn, drawn per exposure, in each
// camera's frame.
std::vector<ShutterMotion> TrueMotions(const PriorBlock& truth,
                                       const SyntheticBlockOptions& options) {
  std::vector<ShutterMotion> motions(truth.images.size());
  if (options.readout_ms <= 0) return motions;
  const std::map<int, Eigen::Vector3d> directions = FlightDirections(truth);
  std::map<int, Eigen::Vector3d> turn_of_exposure;
  std::mt19937_64 rng(options.seed * 15485863 + 17);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double rate = options.turn_rate_deg_s * M_PI / 180;
  for (const auto& [exposure, d] : directions) {
    turn_of_exposure[exposure] =
        rate * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  }
  for (size_t i = 0; i < truth.images.size(); ++i) {
    const ImagePrior& image = truth.images[i];
    const Eigen::Matrix3d& cam_from_world = image.pose.cam_from_world;
    const Eigen::Vector3d angular =
        cam_from_world *
        (image.world_from_platform * turn_of_exposure.at(image.exposure));
    const Eigen::Vector3d linear =
        cam_from_world *
        (options.ground_speed_m_s * directions.at(image.exposure));
    motions[i].readout_s = options.readout_ms / 1000;
    motions[i].motion = {angular.x(), angular.y(), angular.z(),
                         linear.x(),  linear.y(),  linear.z()};
  }
  return motions;
}

void WriteTrueMotions(const PriorBlock& truth,
                      const std::vector<ShutterMotion>& motions,
                      SyntheticBlock* block) {
  if (motions.empty() || motions.front().readout_s <= 0) return;
  std::string text =
      "# Per image its velocities during the readout, camera frame "
      "(rolling_shutter.h): image, wx, wy, wz (rad/s), vx, vy, vz (m/s)\n";
  for (size_t i = 0; i < motions.size(); ++i) {
    text += fmt::format("{},{:.17g}\n", truth.images[i].name,
                        fmt::join(motions[i].motion, ","));
  }
  block->truth_motion = (fs::path(block->folder) / "truth_motion.csv").string();
  WriteFileAtomically(block->truth_motion, text);
}

// Renders every image into block.images and finds the GCP sites each sees
// (by the depth buffer; the pixel with the observation noise).
GcpObservations RenderImages(const PriorBlock& truth, const Rig& rig,
                             const SceneRenderer& renderer,
                             const std::vector<GcpSite>& sites,
                             const std::vector<ShutterMotion>& motions,
                             const SyntheticBlockOptions& options,
                             const SyntheticBlock& block) {
  std::vector<PixelRays> rays;
  for (const RigCamera& camera : rig.cameras) {
    rays.push_back(PixelRays::Compute(camera.intrinsics));
  }
  GcpObservations seen(truth.images.size());
  ParallelFor(
      truth.images.size(), options.num_threads, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) {
          const ImagePrior& image = truth.images[i];
          const CameraIntrinsics& camera = rig.cameras[image.camera].intrinsics;
          std::mt19937_64 rng(options.seed * 7919 + i);
          std::normal_distribution<double> normal(0.0, 1.0);
          RenderOptions look;
          look.gain = static_cast<float>(std::clamp(
              1.0 + options.lighting_jitter * normal(rng), 0.6, 1.4));
          look.noise_sigma = options.noise_sigma;
          look.noise_seed = options.seed * 104729 + i;
          look.texture_seed = static_cast<uint32_t>(options.seed);
          const RenderedImage rendered = renderer.Render(
              camera, rays[image.camera], image.pose, look, motions[i]);
          const std::string path =
              (fs::path(block.images) / image.name).string();
          if (!cv::imwrite(path, rendered.image,
                           {cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality})) {
            throw std::runtime_error(fmt::format("cannot write {}", path));
          }
          for (size_t g = 0; g < sites.size(); ++g) {
            const auto pixel =
                SceneRenderer::VisiblePixel(camera, image.pose, rendered.depth,
                                            sites[g].enu, 0.01, motions[i]);
            if (!pixel) continue;
            const Eigen::Vector2d noisy =
                *pixel + options.gcp_pixel_sigma *
                             Eigen::Vector2d(normal(rng), normal(rng));
            if (noisy.x() < 0 || noisy.y() < 0 || noisy.x() >= camera.width ||
                noisy.y() >= camera.height) {
              continue;
            }
            seen[i].emplace_back(g, noisy);
          }
        }
      });
  return seen;
}

// The rig file a user would have: the focal length off by rig_focal_error,
// the distortion only with rig_distortion.
void WriteNominalRig(Rig rig, const SyntheticBlockOptions& options,
                     const std::string& path) {
  for (RigCamera& camera : rig.cameras) {
    CameraIntrinsics& k = camera.intrinsics;
    k.focal_px *= 1.0 + options.rig_focal_error;
    if (!options.rig_distortion) k.k1 = k.k2 = k.k3 = k.p1 = k.p2 = 0.0;
  }
  WriteRigFile(rig, path);
}

// gcp_list.txt (ODM's, WGS84) with the observations of the sites seen
// twice or more (only those can be triangulated), when there are any.
void WriteGcpList(const PriorBlock& truth, const std::vector<GcpSite>& sites,
                  const GcpObservations& seen, const std::string& folder,
                  SyntheticBlock* block) {
  if (sites.empty()) return;
  std::vector<int> views(sites.size(), 0);
  for (const auto& image : seen) {
    for (const auto& [g, pixel] : image) ++views[g];
  }
  std::string text = "WGS84\n";
  for (size_t i = 0; i < seen.size(); ++i) {
    for (const auto& [g, pixel] : seen[i]) {
      if (views[g] < 2) continue;
      const Eigen::Vector3d lat_lon_alt = truth.enu->ToGeodetic(sites[g].enu);
      text +=
          fmt::format("{:.9f} {:.9f} {:.4f} {:.3f} {:.3f} {} {} {}\n",
                      lat_lon_alt.y(), lat_lon_alt.x(), lat_lon_alt.z(),
                      pixel.x(), pixel.y(), truth.images[i].name, sites[g].name,
                      sites[g].control ? "control" : "check");
      ++block->num_gcp_observations;
    }
  }
  for (int v : views) block->num_gcps += v >= 2;
  if (block->num_gcps > 0) {
    block->gcp = (fs::path(folder) / "gcp_list.txt").string();
    WriteFileAtomically(block->gcp, text);
  }
}

}  // namespace

SyntheticBlock RenderSyntheticBlock(const SyntheticBlockOptions& options,
                                    const std::string& folder) {
  options.Check();
  Timer timer;
  const SimulatedFlight flight = SimulateFlight(FlightPlanOf(options));
  // Exact poses and footprints in the truth's ENU frame: the scene's frame.
  const PriorBlock truth =
      BuildPriorBlock(flight.truth, flight.rig, PriorOptions());
  Box2 extent = truth.FootprintExtent();
  extent.min -= Eigen::Vector2d::Constant(options.scene_margin_m);
  extent.max += Eigen::Vector2d::Constant(options.scene_margin_m);
  UrbanSceneOptions scene_options = options.scene;
  scene_options.ground_elevation = truth.ground_z;
  const UrbanScene scene = UrbanScene::Create(extent, scene_options);
  const SceneRenderer renderer(scene);

  SyntheticBlock block = BlockPaths(folder);
  block.num_images = static_cast<int>(truth.images.size());
  block.num_triangles = static_cast<int>(scene.triangles().size());
  block.num_buildings = static_cast<int>(scene.buildings().size());
  fs::create_directories(block.images);
  const std::vector<GcpSite> sites = PlaceGcpSites(truth, scene, options);
  const std::vector<ShutterMotion> motions = TrueMotions(truth, options);
  const GcpObservations seen =
      RenderImages(truth, flight.rig, renderer, sites, motions, options, block);
  WriteTrueMotions(truth, motions, &block);
  WritePosFile(flight.observed, block.pos);
  WritePosFile(flight.truth, block.truth);
  WriteNominalRig(flight.rig, options, block.rig);
  WriteGcpList(truth, sites, seen, folder, &block);
  WriteFileAtomically((fs::path(folder) / kSettingsFile).string(),
                      SyntheticBlockSettings(options) + "\n");
  // Last: its presence marks a complete block (ExistingSyntheticBlock).
  WriteRigFile(flight.rig, block.truth_rig);
  block.time_s = timer.ElapsedSeconds();
  return block;
}

}  // namespace obsfm
