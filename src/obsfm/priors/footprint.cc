#include "obsfm/priors/footprint.h"

#include <stdexcept>

namespace obsfm {
namespace {

// Ground point of a world ray from `center`, clipped to `max_range` from the
// nadir point. Sets *clipped when the ray misses the ground or is too long.
Eigen::Vector2d GroundPoint(const Eigen::Vector3d& center,
                            const Eigen::Vector3d& ray, double height,
                            double max_range, bool* clipped) {
  const Eigen::Vector2d nadir = center.head<2>();
  const Eigen::Vector2d horizontal = ray.head<2>();
  const double horizontal_norm = horizontal.norm();
  // Going down: distance along the ground = height * |horizontal| / -ray.z.
  if (ray.z() < 0 && height * horizontal_norm < max_range * -ray.z()) {
    return nadir + horizontal * (height / -ray.z());
  }
  *clipped = true;
  if (horizontal_norm <= 1e-12) return nadir;  // straight up
  return nadir + horizontal * (max_range / horizontal_norm);
}

}  // namespace

void FootprintOptions::Check() const {
  if (samples_per_edge < 0) {
    throw std::invalid_argument("samples_per_edge must be >= 0");
  }
  if (!(max_range_factor > 0)) {
    throw std::invalid_argument("max_range_factor must be > 0");
  }
}

std::vector<Eigen::Vector3d> BorderRays(const CameraIntrinsics& intrinsics,
                                        int samples_per_edge) {
  const double w = intrinsics.width, h = intrinsics.height;
  const Eigen::Vector2d corners[4] = {{0, 0}, {w, 0}, {w, h}, {0, h}};
  std::vector<Eigen::Vector3d> rays;
  rays.reserve(4 + 4 * samples_per_edge);
  for (const auto& corner : corners)
    rays.push_back(intrinsics.PixelToRay(corner));
  for (int e = 0; e < 4; ++e) {
    const Eigen::Vector2d& a = corners[e];
    const Eigen::Vector2d& b = corners[(e + 1) % 4];
    for (int s = 1; s <= samples_per_edge; ++s) {
      const double t = static_cast<double>(s) / (samples_per_edge + 1);
      rays.push_back(intrinsics.PixelToRay(a + t * (b - a)));
    }
  }
  return rays;
}

Footprint ComputeFootprint(const CameraPose& pose,
                           const std::vector<Eigen::Vector3d>& border_rays,
                           bool has_distortion, double ground_z,
                           const FootprintOptions& options) {
  Footprint footprint;
  const double height = pose.center.z() - ground_z;
  if (!(height > 0)) return footprint;  // at or below the ground: invalid
  const double max_range = options.max_range_factor * height;
  const Eigen::Matrix3d world_from_cam = pose.WorldFromCam();

  bool clipped = false;
  footprint.axis_point = GroundPoint(pose.center, world_from_cam.col(2), height,
                                     max_range, &clipped);
  clipped = false;
  std::vector<Eigen::Vector2d> points;
  points.reserve(border_rays.size());
  const size_t num_corners = std::min<size_t>(4, border_rays.size());
  for (size_t i = 0; i < num_corners; ++i) {
    points.push_back(GroundPoint(pose.center, world_from_cam * border_rays[i],
                                 height, max_range, &clipped));
  }
  if (has_distortion || clipped) {
    for (size_t i = num_corners; i < border_rays.size(); ++i) {
      points.push_back(GroundPoint(pose.center, world_from_cam * border_rays[i],
                                   height, max_range, &clipped));
    }
  }
  footprint.clipped = clipped;
  footprint.polygon = ConvexHull(points);
  footprint.valid = !footprint.polygon.IsEmpty();
  footprint.center =
      footprint.valid ? footprint.polygon.Centroid() : footprint.axis_point;
  return footprint;
}

}  // namespace obsfm
