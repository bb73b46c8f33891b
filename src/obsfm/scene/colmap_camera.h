#pragma once

#include <optional>
#include <string>
#include <vector>

#include "obsfm/geometry/camera_model.h"

namespace obsfm {

// COLMAP camera model ids used by obsfm.
enum class CameraModelId : int {
  kSimplePinhole = 0,  // f, cx, cy
  kPinhole = 1,        // fx, fy, cx, cy
  kSimpleRadial = 2,   // f, cx, cy, k
  kRadial = 3,         // f, cx, cy, k1, k2
  kOpenCv = 4,         // fx, fy, cx, cy, k1, k2, p1, p2
  kFullOpenCv = 6,     // fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6
};

// The intrinsics of a COLMAP camera of `model` with `params` and size
// (SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV; fx
// and fy averaged). Throws std::runtime_error for another model or too few
// params.
CameraIntrinsics IntrinsicsFromColmap(int model,
                                      const std::vector<double>& params,
                                      int width, int height);

// The simplest COLMAP model that holds `in` exactly, SIMPLE_RADIAL at
// least: SIMPLE_RADIAL (no k2, k3, p1, p2), RADIAL (no k3, p1, p2), OPENCV
// (no k3), else FULL_OPENCV. COLMAP refines every parameter of the model it
// is given, and FULL_OPENCV cameras without a known distortion leave its
// mapper re-initialising where SIMPLE_RADIAL orients the block.
CameraModelId SimplestColmapModel(const CameraIntrinsics& in);

// The model an exported camera gets: `preferred` (a CameraModelId, say its
// database row's: the one `--colmap-camera-model` chose, or COLMAP's) when
// it holds `in` exactly, else SimplestColmapModel.
CameraModelId ExportColmapModel(const CameraIntrinsics& in, int preferred);

// The parameters of `in` in `model`'s order. Throws std::invalid_argument
// when the model cannot hold them (a distortion term it has no parameter
// for, a pinhole model with any distortion).
std::vector<double> ColmapParams(CameraModelId model,
                                 const CameraIntrinsics& in);

// "SIMPLE_RADIAL", ...; and back (nullopt for a name not listed).
const char* ColmapModelName(CameraModelId model);
std::optional<CameraModelId> ColmapModelFromName(const std::string& name);
std::vector<std::string> ColmapModelNames();

}  // namespace obsfm
