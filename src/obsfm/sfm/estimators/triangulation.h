#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "obsfm/scene/reconstruction.h"

namespace obsfm {

// Linear (DLT) triangulation from two or more views: cam_from_world poses
// and undistorted normalised image points (x/z, y/z). Empty when degenerate.
std::optional<Eigen::Vector3d> TriangulateDlt(
    const std::vector<Rigid3d>& cam_from_world,
    const std::vector<Eigen::Vector2d>& normalised);

// The angle at x between the rays from two camera centres, degrees.
double TriangulationAngleDeg(const Eigen::Vector3d& x,
                             const Eigen::Vector3d& c1,
                             const Eigen::Vector3d& c2);

struct TriangulationOptions {
  double max_error_px = 4.0;   // reprojection error of every kept ray
  double min_angle_deg = 1.5;  // largest angle between kept rays
  int max_pair_samples = 40;   // view pairs tried as hypotheses

  void Check() const;  // throws std::invalid_argument
};

// Robust triangulation of one track in a reconstruction: view pairs as
// hypotheses (in front of both, angle >= min), the one consistent with the
// most views refitted on them. Returns the point and the kept elements, or
// nothing when fewer than two views agree.
struct TriangulatedTrack {
  Eigen::Vector3d xyz;
  std::vector<TrackElement> inliers;
};
std::optional<TriangulatedTrack> TriangulateTrack(
    const Reconstruction& reconstruction,
    const std::vector<TrackElement>& elements,
    const TriangulationOptions& options);

// One step of the mappers' track bookkeeping: a track's registered
// elements not yet observing a point join the track's point `point_id`
// (>= 0) where they reproject within max_error_px; a track without one
// (point_id < 0) gets a point triangulated from them (at least two). A
// track of fewer than min_track_length elements is left alone. Returns the
// id of the point created, or -1 when none was.
int64_t TriangulateOrExtendTrack(Reconstruction* reconstruction,
                                 const std::vector<TrackElement>& track,
                                 int64_t point_id, double max_error_px,
                                 size_t min_track_length,
                                 const TriangulationOptions& options);

}  // namespace obsfm
