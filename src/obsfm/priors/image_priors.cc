#include "obsfm/priors/image_priors.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <unordered_set>

#include "obsfm/geometry/geodetic.h"
#include "obsfm/priors/attitude.h"
#include "obsfm/util/error.h"
#include "obsfm/util/logging.h"
#include "obsfm/util/median.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"
#include "obsfm/util/threading.h"

namespace obsfm {
namespace {

std::string CameraIds(const Rig& rig) {
  std::string out;
  for (const auto& c : rig.cameras) out += (out.empty() ? "" : ", ") + c.id;
  return out;
}

int AssignCamera(const PosRecord& record, const Rig& rig,
                 const std::string& source) {
  if (!record.camera.empty()) {
    const int index = rig.FindCamera(record.camera);
    if (index < 0) {
      throw InputError(
          source, record.line,
          fmt::format("unknown rig camera \"{}\" (the rig has: {})",
                      EchoText(record.camera, 40), CameraIds(rig)));
    }
    return index;
  }
  const int match = rig.MatchPattern(record.image);
  if (match == -2) {
    throw InputError(source, record.line,
                     fmt::format("image \"{}\" matches the image_pattern of "
                                 "several rig cameras",
                                 record.image));
  }
  if (match >= 0) return match;
  if (rig.cameras.size() == 1) return 0;
  throw InputError(source, record.line,
                   fmt::format("cannot tell which rig camera took \"{}\": no "
                               "camera column and no image_pattern matches",
                               record.image));
}

}  // namespace

void PriorOptions::Check() const {
  footprint.Check();
  image.Check();
  if (!(assumed_flight_height > 0)) {
    throw std::invalid_argument("assumed_flight_height must be > 0");
  }
  if (ground_elevation && !std::isfinite(*ground_elevation)) {
    throw std::invalid_argument("ground_elevation must be finite");
  }
}

Box2 PriorBlock::FootprintExtent() const {
  Box2 box = Box2::Empty();
  for (const auto& image : images) {
    if (image.footprint.valid) box.Extend(image.footprint.polygon.Envelope());
  }
  return box;
}

int PriorBlock::NumExposures() const {
  return images.empty() ? 0 : images.back().exposure + 1;
}

int PriorBlock::NumInvalidFootprints() const {
  return static_cast<int>(
      std::count_if(images.begin(), images.end(),
                    [](const ImagePrior& p) { return !p.footprint.valid; }));
}

std::vector<double> HeadingsFromTrack(
    const std::vector<Eigen::Vector3d>& positions) {
  const size_t n = positions.size();
  std::vector<double> headings(n, 0.0);
  if (n < 2) return headings;
  std::vector<Eigen::Vector2d> segments(n - 1);
  std::vector<double> lengths(n - 1);
  for (size_t k = 0; k + 1 < n; ++k) {
    segments[k] = (positions[k + 1] - positions[k]).head<2>();
    lengths[k] = segments[k].norm();
  }
  const double median = Median(lengths);
  for (size_t k = 0; k < n; ++k) {
    const bool has_prev = k > 0 && lengths[k - 1] > 0;
    const bool has_next = k + 1 < n && lengths[k] > 0;
    Eigen::Vector2d direction = Eigen::Vector2d::Zero();
    if (has_prev && has_next) {
      const Eigen::Vector2d a = segments[k - 1].normalized();
      const Eigen::Vector2d b = segments[k].normalized();
      if (a.dot(b) > std::cos(30.0 * M_PI / 180.0)) {
        direction = a + b;
      } else {
        direction =
            std::abs(lengths[k - 1] - median) <= std::abs(lengths[k] - median)
                ? a
                : b;
      }
    } else if (has_prev) {
      direction = segments[k - 1];
    } else if (has_next) {
      direction = segments[k];
    }
    headings[k] = direction.norm() > 0 ? HeadingOfDirection(direction)
                  : k > 0              ? headings[k - 1]
                                       : 0.0;
  }
  return headings;
}

namespace {

// Leaves out the records whose position lies more than kMaxKmFromBlock
// from the median (per axis) of all, with a warning each; needs three.
void LeaveOutFarImages(PosData* pos, PriorBlock* block) {
  if (pos->records.size() < 3) return;
  const auto median = [&](int axis) {
    std::vector<double> v;
    for (const PosRecord& r : pos->records) v.push_back(r.position[axis]);
    return Median(std::move(v));
  };
  const Eigen::Vector2d centre(median(0), median(1));
  // Geodetic positions (latitude, longitude) in metres about the centre.
  const std::optional<LocalEnuFrame> frame =
      pos->geodetic
          ? std::optional<LocalEnuFrame>(std::in_place, centre.x(), centre.y())
          : std::nullopt;
  std::vector<PosRecord> kept;
  for (PosRecord& r : pos->records) {
    // Geodetic: the straight line at the datum (the ENU frame's
    // horizontal part alone shrinks with the Earth's curve).
    const double km =
        (frame ? frame->ToEnu(r.position.x(), r.position.y(), 0).norm()
               : (r.position.head<2>() - centre).norm()) /
        1e3;
    if (km <= kMaxKmFromBlock) {
      kept.push_back(std::move(r));
      continue;
    }
    block->far_images.push_back(fmt::format(
        "{}{}: image \"{}\" has its GNSS position {:.0f} km from the "
        "block's (a receiver without a fix, a flipped latitude or longitude "
        "reference?): left out",
        pos->source, r.line > 0 ? fmt::format(":{}", r.line) : "",
        EchoText(r.image, 200), km));
    WarnOnce(block->far_images.back());
  }
  pos->records = std::move(kept);
}

// The records whose image is in `image_folder` (all without one); a
// missing image is an error, or with skip_missing_images a warning and an
// entry of block->missing_images.
PosData RecordsOfImagesThere(const PosData& pos_in,
                             const std::string& image_folder,
                             const PriorOptions& options, PriorBlock* block) {
  std::unordered_set<std::string> on_disk;
  if (!image_folder.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_directory(image_folder, ec)) {
      throw InputError(image_folder, 0, "is not a readable folder");
    }
    for (std::string& name : ListFilesUnder(image_folder)) {
      on_disk.insert(std::move(name));
    }
  }
  PosData pos;
  pos.source = pos_in.source;
  pos.geodetic = pos_in.geodetic;
  for (const PosRecord& r : pos_in.records) {
    if (!image_folder.empty() && !on_disk.count(r.image)) {
      const InputError missing(
          pos.source, r.line,
          fmt::format("image \"{}\" is not in the image folder {}", r.image,
                      image_folder));
      if (!options.skip_missing_images) throw missing;
      spdlog::warn("{}; skipped", missing.what());
      block->missing_images.emplace_back(r.line, r.image);
      continue;
    }
    pos.records.push_back(r);
  }
  if (pos.records.empty() && !pos_in.records.empty()) {
    throw InputError(
        pos.source, 0,
        "none of its images is in the image folder " + image_folder);
  }
  return pos;
}

// Each image's GNSS position in a local ENU frame around the block's mean
// (geodetic records), else as given.
void PlaceInEnu(const PosData& pos, const PriorOptions& options,
                PriorBlock* block) {
  const size_t n = pos.records.size();
  if (!pos.geodetic) {
    for (size_t i = 0; i < n; ++i) {
      block->images[i].gnss_position = pos.records[i].position;
    }
    return;
  }
  double lat = 0, lon = 0;
  for (const auto& r : pos.records) {
    lat += r.position.x();
    lon += r.position.y();
  }
  block->enu.emplace(lat / n, lon / n, 0.0);
  ParallelFor(n, options.num_threads, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const Eigen::Vector3d& p = pos.records[i].position;
      block->images[i].gnss_position = block->enu->ToEnu(p.x(), p.y(), p.z());
    }
  });
}

// The ground plane: the option, the rig file's, the EXIF's, else the
// assumed flying height below the median camera (with a warning). With
// h0 = 0 an elevation maps to the same ENU z at the origin.
void SetGroundPlane(const PriorOptions& options, const Rig& rig,
                    std::optional<double> ground_from_exif,
                    const std::string& source, PriorBlock* block) {
  std::optional<double> ground;
  if (options.ground_elevation) {
    ground = options.ground_elevation;
    block->ground_source = "option";
  } else if (rig.ground_elevation) {
    ground = rig.ground_elevation;
    block->ground_source = "rig";
  } else if (ground_from_exif) {
    ground = ground_from_exif;
    block->ground_source = "exif";
  }
  if (ground) {
    block->ground_z =
        block->enu
            ? block->enu->ToEnu(block->enu->lat0(), block->enu->lon0(), *ground)
                  .z()
            : *ground;
    return;
  }
  std::vector<double> heights;
  for (const ImagePrior& image : block->images) {
    heights.push_back(image.gnss_position.z());
  }
  block->ground_z = Median(heights) - options.assumed_flight_height;
  block->ground_source = "assumed";
  spdlog::warn(
      "{}: no ground elevation given (rig \"ground_elevation\" or "
      "--ground-elevation); assuming the ground {} m below the median "
      "camera height",
      source, options.assumed_flight_height);
}

// Exposures: consecutive rows at one position are one shot of the rig.
// Returns each exposure's position.
std::vector<Eigen::Vector3d> GroupExposures(const PriorOptions& options,
                                            PriorBlock* block) {
  std::vector<Eigen::Vector3d> positions;
  for (ImagePrior& image : block->images) {
    const Eigen::Vector3d& p = image.gnss_position;
    if (positions.empty() ||
        (p - positions.back()).norm() > options.exposure_merge_distance) {
      positions.push_back(p);
    }
    image.exposure = static_cast<int>(positions.size()) - 1;
  }
  return positions;
}

// The platform's attitude from the record: its angles (of the platform, or
// of the camera through its mount), or level along `heading` without any.
Eigen::Matrix3d WorldFromPlatformOf(const PosRecord& r,
                                    const Eigen::Matrix3d& platform_from_camera,
                                    double heading) {
  switch (r.attitude) {
    case AttitudeKind::kNone:
      return WorldFromPlatform(heading, 0.0, 0.0);
    case AttitudeKind::kPlatformYpr:
      return WorldFromPlatform(r.angles[0], r.angles[1], r.angles[2]);
    case AttitudeKind::kCameraOpk:
    case AttitudeKind::kCameraGimbal:
      break;
  }
  // The angles give the camera itself; the platform follows from the
  // mount, for the lever arm.
  const Eigen::Matrix3d world_from_camera =
      r.attitude == AttitudeKind::kCameraOpk
          ? WorldFromCameraOpk(r.angles[0], r.angles[1], r.angles[2])
          : WorldFromCameraGimbal(r.angles[0], r.angles[1], r.angles[2]);
  return world_from_camera * platform_from_camera.transpose();
}

// Every image's pose (Eq. 1) and footprint; images without attitude face
// along `headings` of their exposure.
void PosesAndFootprints(const PosData& pos, const Rig& rig,
                        const PriorOptions& options,
                        const std::vector<double>& headings,
                        PriorBlock* block) {
  // Border rays once per rig camera: the same for all its images.
  std::vector<std::vector<Eigen::Vector3d>> border_rays;
  std::vector<Eigen::Matrix3d> platform_from_camera;
  for (const auto& camera : rig.cameras) {
    border_rays.push_back(
        BorderRays(camera.intrinsics, options.footprint.samples_per_edge));
    platform_from_camera.push_back(camera.PlatformFromCamera());
  }
  ParallelFor(
      pos.records.size(), options.num_threads, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) {
          ImagePrior& image = block->images[i];
          const RigCamera& camera = rig.cameras[image.camera];
          const Eigen::Matrix3d& mount = platform_from_camera[image.camera];
          image.world_from_platform = WorldFromPlatformOf(
              pos.records[i], mount,
              headings.empty() ? 0.0 : headings[image.exposure]);
          image.pose =
              RigCameraPose(image.world_from_platform, image.gnss_position,
                            mount, camera.lever_arm);
          image.footprint =
              ComputeFootprint(image.pose, border_rays[image.camera],
                               camera.intrinsics.HasDistortion(),
                               block->ground_z, options.footprint);
        }
      });
}

}  // namespace

PriorBlock BuildPriorBlock(const PosData& pos_in, const Rig& rig,
                           const PriorOptions& options,
                           const std::string& image_folder,
                           std::optional<double> ground_from_exif) {
  options.Check();
  if (rig.cameras.empty()) throw InputError("the rig has no cameras");
  PriorBlock block;
  block.rig = rig;
  // Cameras and (optionally) files on disk, before any computation.
  PosData pos = RecordsOfImagesThere(pos_in, image_folder, options, &block);
  LeaveOutFarImages(&pos, &block);
  block.images.resize(pos.records.size());
  for (size_t i = 0; i < pos.records.size(); ++i) {
    const PosRecord& r = pos.records[i];
    ImagePrior& image = block.images[i];
    image.name = r.image;
    image.line = r.line;
    image.camera = AssignCamera(r, rig, pos.source);
    image.sigma_xy = r.sigma_xy;
    image.sigma_z = r.sigma_z;
    image.time_s = r.time_s;
  }
  PlaceInEnu(pos, options, &block);
  SetGroundPlane(options, rig, ground_from_exif, pos.source, &block);
  const std::vector<Eigen::Vector3d> exposures =
      GroupExposures(options, &block);
  const bool any_without_attitude = std::any_of(
      pos.records.begin(), pos.records.end(),
      [](const PosRecord& r) { return r.attitude == AttitudeKind::kNone; });
  const std::vector<double> headings = any_without_attitude
                                           ? HeadingsFromTrack(exposures)
                                           : std::vector<double>();
  PosesAndFootprints(pos, rig, options, headings, &block);
  return block;
}

}  // namespace obsfm
