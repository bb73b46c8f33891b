#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "obsfm/geometry/camera_model.h"
#include "obsfm/geometry/rolling_shutter.h"
#include "obsfm/scene/correspondences.h"

namespace obsfm {

// A rigid transform b_from_a: x_b = rotation * x_a + translation.
struct Rigid3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const {
    return rotation * x + translation;
  }
  Rigid3d Inverse() const {
    const Eigen::Quaterniond r = rotation.conjugate();
    return {r, -(r * translation)};
  }
};

// x_b = scale * rotation * x_a + translation.
struct Sim3d {
  double scale = 1.0;
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const {
    return scale * (rotation * x) + translation;
  }
};

struct SfmCamera {
  int64_t camera_id = -1;
  CameraIntrinsics intrinsics;
  // What the rig file or EXIF said: where self-calibration starts and what
  // its priors pull to. focal_known: the focal length came from them;
  // distortion_known: they gave the lens distortion (a rig file's
  // calibration; EXIF gives none).
  CameraIntrinsics prior;
  bool focal_known = false;
  bool distortion_known = false;
  // The COLMAP model of its database row (CameraModelId; -1: none), which
  // the exported model keeps when it holds the refined camera.
  int colmap_model = -1;
  // Rolling shutter: the sensor's readout time in use (0: the camera is
  // modelled as a global shutter; see rolling_shutter.h), and where it came
  // from ("rig", "xmp", "table", or empty).
  double readout_s = 0.0;
  std::string readout_source;

  bool RollingShutter() const { return readout_s > 0; }
};

struct SfmImage {
  int64_t image_id = -1;
  std::string name;
  int64_t camera_id = -1;
  bool registered = false;
  // Images of one rig exposure share it (-1: not part of a rig exposure).
  int64_t exposure = -1;
  Rigid3d cam_from_world;
  std::vector<Eigen::Vector2d> points2D;  // COLMAP pixel convention
  std::vector<int64_t> point3D_ids;       // -1: none
  // GNSS position prior (camera centre in the local ENU frame) and its
  // standard deviations (metres), when known.
  std::optional<Eigen::Vector3d> prior_center;
  Eigen::Vector3d prior_sigma = Eigen::Vector3d::Constant(5.0);
  // Attitude prior (IMU and rig mount: cam_from_world rotation), when known;
  // the global mapper starts rotation averaging from it.
  std::optional<Eigen::Quaterniond> prior_rotation;
  // Rolling shutter (a camera with a readout time): the image's angular and
  // linear velocity during the readout, camera frame (rolling_shutter.h).
  // motion_held: the adjustment drove it past what a flight allows (or off
  // its GNSS track's velocity), so it is held there.
  ImageMotion motion{};
  bool motion_held = false;
  // Capture time (seconds, one clock for the block), when known, and the
  // GNSS track's velocity then (local ENU, m/s; flight_track.h).
  std::optional<double> capture_time_s;
  std::optional<Eigen::Vector3d> track_velocity;

  Eigen::Vector3d Center() const {
    return -(cam_from_world.rotation.conjugate() * cam_from_world.translation);
  }
  size_t NumPoints3D() const;
};

struct SfmPoint {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Matrix<uint8_t, 3, 1> color = Eigen::Matrix<uint8_t, 3, 1>::Zero();
  double error = -1;  // mean reprojection error, pixels
  std::vector<TrackElement> track;
};

// Cameras, images with poses and 2D points, and 3D points with their tracks,
// kept consistent: every track element's image feature names the point.
class Reconstruction {
 public:
  std::map<int64_t, SfmCamera> cameras;
  std::map<int64_t, SfmImage> images;
  // Rig: per camera id its pose in the rig frame (the frame of the first
  // camera), for bundle adjustment with one pose per exposure.
  std::map<int64_t, Rigid3d> cam_from_rig;

  const std::unordered_map<int64_t, SfmPoint>& points() const {
    return points_;
  }
  const SfmPoint& point(int64_t id) const { return points_.at(id); }
  SfmPoint& mutable_point(int64_t id) { return points_.at(id); }

  int64_t AddPoint(const Eigen::Vector3d& xyz,
                   const std::vector<TrackElement>& track);
  void AddObservation(int64_t point_id, const TrackElement& element);
  // Drops the observation; a point left with fewer than 2 is deleted.
  void DeleteObservation(int64_t point_id, const TrackElement& element);
  void DeletePoint(int64_t point_id);

  std::vector<int64_t> RegisteredImageIds() const;
  size_t NumRegistered() const;
  size_t NumObservations() const;

  // cam_from_world when row `row` of the image was read (the pose itself
  // for a global-shutter camera).
  Rigid3d CamFromWorldAtRow(const SfmImage& image, double row) const;
  // Reprojection error of one observation in pixels (infinite behind the
  // camera); a rolling-shutter image's at the time of the row it lands on.
  double ReprojectionError(const Eigen::Vector3d& xyz,
                           const TrackElement& element) const;
  // Whether two rays of the track meet at min_angle_deg or more (stops at
  // the first such pair: long tracks have many).
  bool HasTriangulationAngle(const SfmPoint& point, double min_angle_deg) const;
  // Recomputes every point's mean error; returns the RMSE over all
  // observations (pixels).
  double UpdateErrors();

  // Removes observations with reprojection error above max_error_px and
  // points whose largest ray angle is below min_angle_deg; returns the
  // number of observations removed.
  size_t FilterPoints(double max_error_px, double min_angle_deg);
  // The same for the points seen by the given images only.
  size_t FilterPoints(const std::vector<int64_t>& point_ids,
                      double max_error_px, double min_angle_deg);

  // cam_from_rig of every camera from the registered images: the mean of
  // cam_from_world * ref_from_world^-1 over the exposures where the first
  // camera (the reference) and this one are both registered. Cameras without
  // such an exposure get none.
  void EstimateCamFromRig();

  // Applies x_new = sim * x to points and cameras.
  void Transform(const Sim3d& sim);

 private:
  std::unordered_map<int64_t, SfmPoint> points_;
  int64_t next_point_id_ = 1;
};

}  // namespace obsfm
