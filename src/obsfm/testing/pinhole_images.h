#pragma once

#include <string>

#include "obsfm/scene/reconstruction.h"

namespace obsfm {

// `num_images` registered images (ids 1.., named image1..) of one camera
// (id 1: 100 x 100 px, focal 100 px, principal point (50, 50), no
// distortion), image k at x = k - 1 looking down +z, each with
// `num_features` features at (0, 0) and no points: projections the tests
// work out by hand.
inline Reconstruction PinholeImagesAlongX(int num_images, int num_features) {
  Reconstruction rec;
  SfmCamera camera;
  camera.camera_id = 1;
  camera.intrinsics.width = camera.intrinsics.height = 100;
  camera.intrinsics.focal_px = 100;
  camera.intrinsics.cx = camera.intrinsics.cy = 50;
  rec.cameras[1] = camera;
  for (int64_t id = 1; id <= num_images; ++id) {
    SfmImage image;
    image.image_id = id;
    image.name = "image" + std::to_string(id);
    image.camera_id = 1;
    image.registered = true;
    image.cam_from_world.translation = {-double(id - 1), 0, 0};
    image.points2D.assign(num_features, Eigen::Vector2d(0, 0));
    image.point3D_ids.assign(num_features, -1);
    rec.images[id] = image;
  }
  return rec;
}

}  // namespace obsfm
