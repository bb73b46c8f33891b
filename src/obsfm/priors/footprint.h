#pragma once

#include <Eigen/Core>
#include <vector>

#include "obsfm/geometry/camera_model.h"
#include "obsfm/geometry/polygon.h"
#include "obsfm/priors/camera_pose.h"

namespace obsfm {

struct FootprintOptions {
  // Border samples between two image corners, used when the lens distorts
  // or a corner ray misses the ground (so curved or clipped borders are
  // followed).
  int samples_per_edge = 8;
  // Rays at or above the horizon, and ground points farther than this from
  // the camera's nadir point, are clipped to this horizontal distance, in
  // multiples of the camera's height above the ground plane.
  double max_range_factor = 10.0;

  void Check() const;  // throws std::invalid_argument
};

// The ground region an image sees, on the plane z = ground_z.
struct Footprint {
  // Convex hull of the ground points of the border rays (finite, convex).
  ConvexPolygon polygon;
  // Footprint centre: the area centroid of the polygon. The optical axis
  // point lies in the near half of an oblique footprint, so the centroid
  // represents the covered region (for neighbour order and distances) better.
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  // Where the optical axis meets the ground (clipped like the border).
  Eigen::Vector2d axis_point = Eigen::Vector2d::Zero();
  bool clipped = false;  // some border ray was clipped at the maximum range
  // False when the camera is not above the ground plane or the polygon has
  // no area: such a footprint intersects nothing.
  bool valid = false;

  double Area() const { return polygon.Area(); }
};

// Border rays of a camera in its own frame, distortion removed: the four
// corners first, then `samples_per_edge` points between each pair of
// corners, clockwise from the top-left corner.
std::vector<Eigen::Vector3d> BorderRays(const CameraIntrinsics& intrinsics,
                                        int samples_per_edge);

// Footprint from precomputed border rays (BorderRays). When the camera has
// no distortion and the four corner rays meet the ground within range, the
// corners alone give the exact footprint; otherwise every sample is used.
Footprint ComputeFootprint(const CameraPose& pose,
                           const std::vector<Eigen::Vector3d>& border_rays,
                           bool has_distortion, double ground_z,
                           const FootprintOptions& options);

}  // namespace obsfm
