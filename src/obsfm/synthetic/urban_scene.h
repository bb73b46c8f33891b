#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "obsfm/geometry/polygon.h"

namespace obsfm {

// A textured 3D scene for rendering synthetic oblique blocks: terrain with
// relief (a triangulated height field) and box buildings with facades and
// flat roofs, so that oblique views see walls and the scene is not a plane.
struct UrbanSceneOptions {
  double ground_elevation = 0.0;  // mean terrain height, metres (ENU z)
  double terrain_cell_m = 5.0;    // height-field grid spacing
  double relief_m = 6.0;          // terrain heights within about +-relief
  double relief_wavelength_m = 220.0;
  // Buildings on a jittered grid of this spacing; each grid cell holds one
  // with this probability.
  double building_spacing_m = 42.0;
  double building_probability = 0.55;
  double building_min_size_m = 12.0, building_max_size_m = 30.0;
  double building_min_height_m = 6.0, building_max_height_m = 28.0;
  uint32_t seed = 7;

  void Check() const;  // throws std::invalid_argument
};

enum class SurfaceKind : uint8_t { kGround, kWall, kRoof };

struct SceneTriangle {
  Eigen::Vector3d v[3];
  Eigen::Vector3d normal;  // unit, outward
  SurfaceKind kind = SurfaceKind::kGround;
  int building = -1;
  // Walls: texture u = dot(point - wall_origin, wall_axis).
  Eigen::Vector3d wall_origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d wall_axis = Eigen::Vector3d::Zero();
};

struct Building {
  Eigen::Vector2d corners[4];  // counter-clockwise seen from above
  double base_z = 0.0, top_z = 0.0;
  bool Contains(const Eigen::Vector2d& xy, double margin = 0.0) const;
};

class UrbanScene {
 public:
  // Terrain over `extent` (ENU metres) with buildings inside it.
  static UrbanScene Create(const Box2& extent,
                           const UrbanSceneOptions& options);

  const std::vector<SceneTriangle>& triangles() const { return triangles_; }
  const std::vector<Building>& buildings() const { return buildings_; }
  const Box2& extent() const { return extent_; }
  const UrbanSceneOptions& options() const { return options_; }

  // Height of the triangulated terrain surface (not the buildings) at xy;
  // the ground elevation outside the extent.
  double TerrainHeight(const Eigen::Vector2d& xy) const;
  // True when xy lies on open ground: inside the extent and outside every
  // building by `margin` metres.
  bool IsOpenGround(const Eigen::Vector2d& xy, double margin) const;

 private:
  double SmoothHeight(double x, double y) const;  // at grid vertices

  UrbanSceneOptions options_;
  Box2 extent_;
  int cols_ = 0, rows_ = 0;      // grid vertices
  std::vector<double> heights_;  // rows_ x cols_
  std::vector<SceneTriangle> triangles_;
  std::vector<Building> buildings_;
};

}  // namespace obsfm
