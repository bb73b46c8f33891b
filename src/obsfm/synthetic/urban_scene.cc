#include "obsfm/synthetic/urban_scene.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "obsfm/synthetic/procedural_texture.h"

namespace obsfm {
namespace {

SceneTriangle MakeTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                           const Eigen::Vector3d& c, SurfaceKind kind,
                           int building) {
  SceneTriangle t;
  t.v[0] = a;
  t.v[1] = b;
  t.v[2] = c;
  t.normal = (b - a).cross(c - a).normalized();
  t.kind = kind;
  t.building = building;
  return t;
}

double Cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

}  // namespace

void UrbanSceneOptions::Check() const {
  if (!(terrain_cell_m > 0.1)) {
    throw std::invalid_argument("terrain_cell_m must be > 0.1");
  }
  if (!(relief_m >= 0) || !(relief_wavelength_m > 0)) {
    throw std::invalid_argument("relief must be >= 0, its wavelength > 0");
  }
  if (!(building_probability >= 0 && building_probability <= 1)) {
    throw std::invalid_argument("building_probability must lie in [0, 1]");
  }
  if (!(building_min_size_m > 0) || building_max_size_m < building_min_size_m ||
      building_max_size_m > 0.9 * building_spacing_m) {
    throw std::invalid_argument(
        "building sizes must satisfy 0 < min <= max <= 0.9 x spacing");
  }
  if (!(building_min_height_m > 0) ||
      building_max_height_m < building_min_height_m) {
    throw std::invalid_argument("building heights must satisfy 0 < min <= max");
  }
}

bool Building::Contains(const Eigen::Vector2d& xy, double margin) const {
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d edge = corners[(i + 1) % 4] - corners[i];
    // Signed distance to the left of the (counter-clockwise) edge.
    if (Cross2(edge, xy - corners[i]) / edge.norm() < -margin) return false;
  }
  return true;
}

double UrbanScene::SmoothHeight(double x, double y) const {
  const double w = options_.relief_wavelength_m;
  const uint32_t seed = options_.seed ^ 0x4e1fu;
  const double h = ValueNoise(x / w, y / w, seed) +
                   0.45 * ValueNoise(x / (0.43 * w), y / (0.43 * w), seed + 1) +
                   0.2 * ValueNoise(x / (0.19 * w), y / (0.19 * w), seed + 2);
  return options_.ground_elevation + options_.relief_m * h / 1.2;
}

UrbanScene UrbanScene::Create(const Box2& extent,
                              const UrbanSceneOptions& options) {
  options.Check();
  if (extent.IsEmpty() || extent.Width() <= 0 || extent.Height() <= 0) {
    throw std::invalid_argument("the scene extent is empty");
  }
  UrbanScene scene;
  scene.options_ = options;
  const double cell = options.terrain_cell_m;
  scene.cols_ = static_cast<int>(std::ceil(extent.Width() / cell)) + 1;
  scene.rows_ = static_cast<int>(std::ceil(extent.Height() / cell)) + 1;
  scene.extent_.min = extent.min;
  scene.extent_.max =
      extent.min + cell * Eigen::Vector2d(scene.cols_ - 1, scene.rows_ - 1);
  scene.heights_.resize(static_cast<size_t>(scene.cols_) * scene.rows_);
  auto vertex = [&](int c, int r) -> Eigen::Vector3d {
    const Eigen::Vector2d xy = extent.min + cell * Eigen::Vector2d(c, r);
    return {xy.x(), xy.y(),
            scene.heights_[static_cast<size_t>(r) * scene.cols_ + c]};
  };
  for (int r = 0; r < scene.rows_; ++r) {
    for (int c = 0; c < scene.cols_; ++c) {
      const Eigen::Vector2d xy = extent.min + cell * Eigen::Vector2d(c, r);
      scene.heights_[static_cast<size_t>(r) * scene.cols_ + c] =
          scene.SmoothHeight(xy.x(), xy.y());
    }
  }
  auto& tris = scene.triangles_;
  tris.reserve(static_cast<size_t>(scene.cols_) * scene.rows_ * 2);
  for (int r = 0; r + 1 < scene.rows_; ++r) {
    for (int c = 0; c + 1 < scene.cols_; ++c) {
      // Counter-clockwise from above: normals point up.
      tris.push_back(MakeTriangle(vertex(c, r), vertex(c + 1, r),
                                  vertex(c + 1, r + 1), SurfaceKind::kGround,
                                  -1));
      tris.push_back(MakeTriangle(vertex(c, r), vertex(c + 1, r + 1),
                                  vertex(c, r + 1), SurfaceKind::kGround, -1));
    }
  }

  // Buildings on a jittered grid, inside the extent.
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double spacing = options.building_spacing_m;
  for (double gy = extent.min.y() + 0.5 * spacing;
       gy + 0.5 * spacing <= scene.extent_.max.y(); gy += spacing) {
    for (double gx = extent.min.x() + 0.5 * spacing;
         gx + 0.5 * spacing <= scene.extent_.max.x(); gx += spacing) {
      // Draw every number for every cell so that layouts do not shift
      // when the probability changes.
      const double present = unit(rng);
      const double sx = options.building_min_size_m +
                        unit(rng) * (options.building_max_size_m -
                                     options.building_min_size_m);
      const double sy = options.building_min_size_m +
                        unit(rng) * (options.building_max_size_m -
                                     options.building_min_size_m);
      const double height = options.building_min_height_m +
                            unit(rng) * (options.building_max_height_m -
                                         options.building_min_height_m);
      const double angle = unit(rng) * M_PI / 2;
      const double room_x = 0.5 * (spacing - sx) - 1.0;
      const double room_y = 0.5 * (spacing - sy) - 1.0;
      const Eigen::Vector2d centre(gx + (2 * unit(rng) - 1) * room_x * 0.8,
                                   gy + (2 * unit(rng) - 1) * room_y * 0.8);
      if (present >= options.building_probability) continue;
      // Half-diagonal bound: skip rotated boxes that would cross cells.
      const Eigen::Vector2d ax(std::cos(angle), std::sin(angle));
      const Eigen::Vector2d ay(-ax.y(), ax.x());
      Building b;
      b.corners[0] = centre - 0.5 * sx * ax - 0.5 * sy * ay;
      b.corners[1] = centre + 0.5 * sx * ax - 0.5 * sy * ay;
      b.corners[2] = centre + 0.5 * sx * ax + 0.5 * sy * ay;
      b.corners[3] = centre - 0.5 * sx * ax + 0.5 * sy * ay;
      double low = 1e300, high = -1e300;
      for (const auto& corner : b.corners) {
        const double z = scene.TerrainHeight(corner);
        low = std::min(low, z);
        high = std::max(high, z);
      }
      // Sunk below the lowest corner so that no gap shows on slopes.
      b.base_z = low - 1.0;
      b.top_z = high + height;
      const int id = static_cast<int>(scene.buildings_.size());
      scene.buildings_.push_back(b);
      for (int i = 0; i < 4; ++i) {
        const Eigen::Vector2d& p = b.corners[i];
        const Eigen::Vector2d& q = b.corners[(i + 1) % 4];
        const Eigen::Vector3d p0(p.x(), p.y(), b.base_z),
            q0(q.x(), q.y(), b.base_z), p1(p.x(), p.y(), b.top_z),
            q1(q.x(), q.y(), b.top_z);
        // Outward normals: corners run counter-clockwise.
        SceneTriangle t1 = MakeTriangle(p0, q0, q1, SurfaceKind::kWall, id);
        SceneTriangle t2 = MakeTriangle(p0, q1, p1, SurfaceKind::kWall, id);
        for (SceneTriangle* t : {&t1, &t2}) {
          t->wall_origin = p0;
          t->wall_axis = (q0 - p0).normalized();
        }
        tris.push_back(t1);
        tris.push_back(t2);
      }
      const Eigen::Vector3d r0(b.corners[0].x(), b.corners[0].y(), b.top_z),
          r1(b.corners[1].x(), b.corners[1].y(), b.top_z),
          r2(b.corners[2].x(), b.corners[2].y(), b.top_z),
          r3(b.corners[3].x(), b.corners[3].y(), b.top_z);
      tris.push_back(MakeTriangle(r0, r1, r2, SurfaceKind::kRoof, id));
      tris.push_back(MakeTriangle(r0, r2, r3, SurfaceKind::kRoof, id));
    }
  }
  return scene;
}

double UrbanScene::TerrainHeight(const Eigen::Vector2d& xy) const {
  const double cell = options_.terrain_cell_m;
  const Eigen::Vector2d g = (xy - extent_.min) / cell;
  if (!(g.x() >= 0 && g.y() >= 0 && g.x() <= cols_ - 1 && g.y() <= rows_ - 1)) {
    return options_.ground_elevation;
  }
  const int c = std::min(static_cast<int>(g.x()), cols_ - 2);
  const int r = std::min(static_cast<int>(g.y()), rows_ - 2);
  const double u = g.x() - c, v = g.y() - r;
  auto h = [&](int cc, int rr) {
    return heights_[static_cast<size_t>(rr) * cols_ + cc];
  };
  // The two triangles of a cell split along its (0,0)-(1,1) diagonal.
  if (u >= v) {
    return h(c, r) + u * (h(c + 1, r) - h(c, r)) +
           v * (h(c + 1, r + 1) - h(c + 1, r));
  }
  return h(c, r) + v * (h(c, r + 1) - h(c, r)) +
         u * (h(c + 1, r + 1) - h(c, r + 1));
}

bool UrbanScene::IsOpenGround(const Eigen::Vector2d& xy, double margin) const {
  if (xy.x() < extent_.min.x() + margin || xy.y() < extent_.min.y() + margin ||
      xy.x() > extent_.max.x() - margin || xy.y() > extent_.max.y() - margin) {
    return false;
  }
  for (const Building& b : buildings_) {
    if (b.Contains(xy, margin)) return false;
  }
  return true;
}

}  // namespace obsfm
