#include "obsfm/pipeline/mapper_input.h"

#include <spdlog/spdlog.h>

#include <cmath>

#include "obsfm/geometry/geodetic.h"
#include "obsfm/sfm/tracks.h"

namespace obsfm {

std::vector<DbImage> ReadPriorPositions(
    const Database& db, std::optional<Eigen::Vector2d>* gps_origin) {
  std::vector<DbImage> images = db.ReadImages();
  if (gps_origin) gps_origin->reset();
  if (db.ReadInfo(kPriorPositionsKey) == std::string(kPriorPositionsLocalEnu)) {
    return images;
  }
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  size_t with_prior = 0;
  for (const DbImage& d : images) {
    if (!d.prior_t.allFinite()) continue;
    const bool lat_lon = std::abs(d.prior_t.x()) <= 90 &&
                         std::abs(d.prior_t.y()) <= 180 &&
                         d.prior_t.head<2>().norm() > 0;
    // A prior rotation or a position no GPS can have: obsfm's metres (a
    // database of an earlier obsfm, not marked).
    if (d.prior_q.allFinite() || !lat_lon) return images;
    sum += d.prior_t.head<2>();
    ++with_prior;
  }
  if (with_prior == 0) return images;
  const Eigen::Vector2d origin = sum / static_cast<double>(with_prior);
  const LocalEnuFrame frame(origin.x(), origin.y(), 0.0);
  for (DbImage& d : images) {
    if (d.prior_t.allFinite()) {
      d.prior_t = frame.ToEnu(d.prior_t.x(), d.prior_t.y(), d.prior_t.z());
    }
  }
  spdlog::warn(
      "{}: the prior positions of {} images are COLMAP's GPS (latitude, "
      "longitude, altitude): converted to local ENU metres around {:.7f}, "
      "{:.7f}",
      db.path(), with_prior, origin.x(), origin.y());
  if (gps_origin) *gps_origin = origin;
  return images;
}

MapperInput LoadMapperInput(const Database& db,
                            const std::set<uint64_t>* only_pairs,
                            std::optional<Eigen::Vector2d>* gps_origin) {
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
  for (const DbImage& d : ReadPriorPositions(db, gps_origin)) {
    SfmImage image;
    image.image_id = d.image_id;
    image.name = d.name;
    image.camera_id = d.camera_id;
    for (const FeatureKeypoint& k : db.ReadKeypoints(d.image_id)) {
      image.points2D.emplace_back(k.x, k.y);
    }
    image.point3D_ids.assign(image.points2D.size(), -1);
    if (d.prior_t.allFinite()) image.prior_center = d.prior_t;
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
