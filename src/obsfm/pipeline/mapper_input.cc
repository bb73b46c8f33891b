#include "obsfm/pipeline/mapper_input.h"

#include "obsfm/sfm/tracks.h"

namespace obsfm {

MapperInput LoadMapperInput(const Database& db,
                            const std::set<uint64_t>* only_pairs) {
  MapperInput input;
  for (const DbCamera& c : db.ReadCameras()) {
    SfmCamera camera;
    camera.camera_id = c.camera_id;
    camera.intrinsics = IntrinsicsOf(c);
    camera.prior = camera.intrinsics;
    camera.focal_known = c.prior_focal_length;
    camera.distortion_known = camera.intrinsics.HasDistortion();
    input.scene.cameras[c.camera_id] = camera;
  }
  for (const DbImage& d : db.ReadImages()) {
    SfmImage image;
    image.image_id = d.image_id;
    image.name = d.name;
    image.camera_id = d.camera_id;
    for (const FeatureKeypoint& k : db.ReadKeypoints(d.image_id)) {
      image.points2D.emplace_back(k.x, k.y);
    }
    image.point3D_ids.assign(image.points2D.size(), -1);
    if (d.prior_t.allFinite()) image.prior_center = d.prior_t;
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
