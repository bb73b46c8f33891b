#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "obsfm/geometry/camera_model.h"

namespace obsfm {

// Mount angles of a rig camera, degrees (see attitude.h for the convention).
struct MountAngles {
  double yaw = 0.0;
  double pitch = 0.0;
  double roll = 0.0;
};

struct RigCamera {
  std::string id;
  CameraIntrinsics intrinsics;
  MountAngles mount;
  // Projection centre relative to the GNSS position, platform frame, metres.
  Eigen::Vector3d lever_arm = Eigen::Vector3d::Zero();
  // Glob on the image file name that assigns images to this camera.
  std::string image_pattern;
  // Sensor size when given as focal_mm + sensor_mm (kept for writing back).
  std::optional<double> focal_mm;
  std::optional<Eigen::Vector2d> sensor_mm;
  // Rolling shutter: the time the sensor takes to read a frame, top row to
  // bottom (0: a global shutter, or unknown), and where it came from: "rig"
  // (the rig file's readout_ms), "xmp" (the image's metadata) or "table"
  // (the camera model's entry in rolling_shutter_table.h).
  double readout_s = 0.0;
  std::string readout_source;

  // platform_from_camera rotation of the mount.
  Eigen::Matrix3d PlatformFromCamera() const;
};

struct Rig {
  std::vector<RigCamera> cameras;
  // Mean ground elevation in the frame of the POS positions.
  std::optional<double> ground_elevation;

  // Index of the camera with this id, or -1.
  int FindCamera(const std::string& id) const;
  // Index of the only camera whose image_pattern matches, -1 if none,
  // -2 if several do.
  int MatchPattern(const std::string& image_name) const;
};

// Reads the rig JSON of docs/interfaces.md. Throws InputError with
// "FILE:LINE: what is wrong" for unreadable files and invalid values.
Rig ReadRigFile(const std::string& path);
// Parses rig JSON text; `path` is only used in messages.
Rig ParseRig(const std::string& text, const std::string& path);

std::string RigToJson(const Rig& rig);
void WriteRigFile(const Rig& rig, const std::string& path);

}  // namespace obsfm
