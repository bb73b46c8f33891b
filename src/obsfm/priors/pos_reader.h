#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace obsfm {

// What the attitude angles of a POS record describe.
enum class AttitudeKind {
  kNone,          // no attitude: heading from the flight direction, level
  kPlatformYpr,   // platform yaw/pitch/roll (aircraft convention, NED)
  kCameraOpk,     // camera omega/phi/kappa (photogrammetric)
  kCameraGimbal,  // camera yaw/pitch/roll of a gimbal (DJI XMP)
};

// One exposure of one camera: a row of a POS file, or the EXIF of an image.
struct PosRecord {
  std::string image;  // file name relative to the image folder
  int line = 0;       // line in the POS file, 0 when read from EXIF
  // (lat, lon, alt) in degrees/metres when geodetic, else ENU (x, y, z).
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  AttitudeKind attitude = AttitudeKind::kNone;
  // (yaw, pitch, roll) or (omega, phi, kappa), degrees, per `attitude`.
  Eigen::Vector3d angles = Eigen::Vector3d::Zero();
  std::string camera;  // rig camera id; empty: from the rig's patterns
  std::optional<double> sigma_xy;
  std::optional<double> sigma_z;
  // Capture time, seconds on one clock for the whole file (POS column
  // `time`, or EXIF DateTimeOriginal with its sub-seconds).
  std::optional<double> time_s;
};

struct PosData {
  std::string source;     // file path, or the image folder for EXIF
  bool geodetic = false;  // positions are lat/lon/alt
  std::vector<PosRecord> records;
};

// Reads a POS CSV file of docs/interfaces.md. Every problem is an
// InputError "FILE:LINE: what is wrong"; unknown columns are ignored with a
// warning.
PosData ReadPosFile(const std::string& path);
// Parses POS lines (lines[0] is line 1); `path` is only used in messages.
PosData ParsePos(const std::vector<std::string>& lines,
                 const std::string& path);

// Writes records as a POS CSV with every column the records use.
std::string PosToCsv(const PosData& pos);
void WritePosFile(const PosData& pos, const std::string& path);

}  // namespace obsfm
