#pragma once

#include <vector>

#include "obsfm/geometry/camera_model.h"

namespace obsfm {

// COLMAP camera model ids used by obsfm.
enum class CameraModelId : int {
  kSimplePinhole = 0,  // f, cx, cy
  kPinhole = 1,        // fx, fy, cx, cy
  kSimpleRadial = 2,   // f, cx, cy, k
  kOpenCv = 4,         // fx, fy, cx, cy, k1, k2, p1, p2
  kFullOpenCv = 6,     // fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6
};

// The intrinsics of a COLMAP camera of `model` with `params` and size
// (SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, OPENCV, FULL_OPENCV; fx and fy
// averaged). Throws std::runtime_error for another model or too few params.
CameraIntrinsics IntrinsicsFromColmap(int model,
                                      const std::vector<double>& params,
                                      int width, int height);

}  // namespace obsfm
