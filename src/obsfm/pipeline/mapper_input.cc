#include "obsfm/pipeline/mapper_input.h"

#include <spdlog/spdlog.h>

#include <cmath>

#include "obsfm/geometry/geodetic.h"
#include "obsfm/sfm/tracks.h"

namespace obsfm {

namespace {

// 3.8's prior columns: obsfm's metres, or COLMAP's GPS degrees (a position
// no GPS can have, or a prior rotation, says obsfm's: an unmarked database
// of an earlier obsfm).
bool UnstatedPositionsAreGps(const Database& db,
                             const std::vector<DbImage>& images) {
  if (db.ReadInfo(kPriorPositionsKey) == std::string(kPriorPositionsLocalEnu))
    return false;
  size_t with_prior = 0;
  for (const DbImage& d : images) {
    if (d.prior_frame != PriorPositionFrame::kUnstated ||
        !d.prior_t.allFinite()) {
      continue;
    }
    const bool lat_lon = std::abs(d.prior_t.x()) <= 90 &&
                         std::abs(d.prior_t.y()) <= 180 &&
                         d.prior_t.head<2>().norm() > 0;
    if (d.prior_q.allFinite() || !lat_lon) return false;
    ++with_prior;
  }
  return with_prior > 0;
}

bool IsGeodetic(const DbImage& d, bool unstated_gps) {
  return d.prior_t.allFinite() &&
         (d.prior_frame == PriorPositionFrame::kWgs84 ||
          (d.prior_frame == PriorPositionFrame::kUnstated && unstated_gps));
}

// Whether a 4.x prior gives the position's sigmas (a covariance with a
// positive diagonal).
bool HasPositionSigma(const DbImage& image) {
  return image.prior_covariance.allFinite() &&
         (image.prior_covariance.diagonal().array() > 0).all();
}

}  // namespace

std::vector<DbImage> ReadPriorPositions(
    const Database& db, std::optional<Eigen::Vector2d>* gps_origin,
    const std::optional<Eigen::Vector2d>& origin, bool warn) {
  std::vector<DbImage> images = db.ReadImages();
  if (gps_origin) gps_origin->reset();
  for (DbImage& d : images) {
    if (d.prior_frame != PriorPositionFrame::kUnconvertible ||
        !d.prior_t.allFinite()) {
      continue;
    }
    if (warn) {
      spdlog::warn(
          "{}: image {}: its pose prior is in coordinate system {}, which "
          "obsfm cannot convert (it reads WGS84, 0, and CARTESIAN, 1): mapped "
          "without it",
          db.path(), d.name, d.prior_coordinate_system);
    }
    d.prior_t.setConstant(std::nan(""));
  }
  const bool unstated_gps = UnstatedPositionsAreGps(db, images);
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  size_t geodetic = 0;
  for (const DbImage& d : images) {
    if (!IsGeodetic(d, unstated_gps)) continue;
    sum += d.prior_t.head<2>();
    ++geodetic;
  }
  if (geodetic == 0) return images;
  const Eigen::Vector2d at =
      origin ? *origin : Eigen::Vector2d(sum / static_cast<double>(geodetic));
  const LocalEnuFrame frame(at.x(), at.y(), 0.0);
  for (DbImage& d : images) {
    if (!IsGeodetic(d, unstated_gps)) continue;
    d.prior_t = frame.ToEnu(d.prior_t.x(), d.prior_t.y(), d.prior_t.z());
    d.prior_frame = PriorPositionFrame::kCartesian;
  }
  if (warn && !origin) {
    spdlog::warn(
        "{}: the prior positions of {} images are GPS latitudes, longitudes "
        "and altitudes: converted to local ENU metres around {:.7f}, {:.7f}",
        db.path(), geodetic, at.x(), at.y());
  }
  if (gps_origin && !origin) *gps_origin = at;
  return images;
}

MapperInput LoadMapperInput(const Database& db,
                            const std::set<uint64_t>* only_pairs,
                            std::optional<Eigen::Vector2d>* gps_origin,
                            const std::optional<Eigen::Vector2d>& origin,
                            std::set<int64_t>* sigmas_from_database) {
  MapperInput input;
  const std::map<int64_t, Database::CameraReadout> readouts =
      db.ReadCameraReadouts();
  for (const DbCamera& c : db.ReadCameras()) {
    SfmCamera camera;
    camera.camera_id = c.camera_id;
    camera.intrinsics = IntrinsicsOf(c, db.path());
    camera.prior = camera.intrinsics;
    camera.focal_known = c.prior_focal_length;
    camera.distortion_known = camera.intrinsics.HasDistortion();
    camera.colmap_model = c.model;
    if (const auto r = readouts.find(c.camera_id); r != readouts.end()) {
      camera.readout_s = r->second.readout_s;
      camera.readout_source = r->second.source;
    }
    input.scene.cameras[c.camera_id] = camera;
  }
  // A frame of several images is a rig's exposure.
  std::map<int64_t, size_t> frame_sizes;
  const std::vector<DbImage> rows = ReadPriorPositions(db, gps_origin, origin);
  for (const DbImage& d : rows) {
    if (d.frame_id >= 0) ++frame_sizes[d.frame_id];
  }
  for (const DbImage& d : rows) {
    SfmImage image;
    image.image_id = d.image_id;
    image.name = d.name;
    image.camera_id = d.camera_id;
    for (const FeatureKeypoint& k : db.ReadKeypoints(d.image_id)) {
      image.points2D.emplace_back(k.x, k.y);
    }
    image.point3D_ids.assign(image.points2D.size(), -1);
    if (d.prior_t.allFinite()) image.prior_center = d.prior_t;
    if (HasPositionSigma(d)) {
      image.prior_sigma = d.prior_covariance.diagonal().cwiseSqrt();
      if (sigmas_from_database) sigmas_from_database->insert(d.image_id);
    }
    if (d.frame_id >= 0 && frame_sizes[d.frame_id] > 1)
      image.exposure = d.frame_id;
    if (d.prior_q.allFinite() && d.prior_q.norm() > 0.5) {
      image.prior_rotation = Eigen::Quaterniond(d.prior_q[0], d.prior_q[1],
                                                d.prior_q[2], d.prior_q[3])
                                 .normalized();
    }
    input.scene.images[d.image_id] = std::move(image);
  }
  for (VerifiedPair& pair : db.ReadVerifiedPairs()) {
    if (only_pairs &&
        !only_pairs->count(Database::PairId(pair.image_id1, pair.image_id2))) {
      continue;
    }
    if (IsUsableTwoViewConfig(pair.config))
      input.pairs.push_back(std::move(pair));
  }
  std::map<int64_t, const std::vector<Eigen::Vector2d>*> points2D;
  for (const auto& [id, image] : input.scene.images) {
    points2D[id] = &image.points2D;
  }
  input.tracks = BuildObservationTracks(points2D, &input.pairs);
  return input;
}

}  // namespace obsfm
