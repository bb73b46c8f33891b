#include "obsfm/scene/colmap_camera.h"

#include <stdexcept>
#include <string>

namespace obsfm {

CameraIntrinsics IntrinsicsFromColmap(int model, const std::vector<double>& p,
                                      int width, int height) {
  CameraIntrinsics in;
  in.width = width;
  in.height = height;
  const auto m = static_cast<CameraModelId>(model);
  try {
    switch (m) {
      case CameraModelId::kSimplePinhole:
      case CameraModelId::kSimpleRadial:
        in.focal_px = p.at(0);
        in.cx = p.at(1);
        in.cy = p.at(2);
        if (m == CameraModelId::kSimpleRadial) in.k1 = p.at(3);
        break;
      case CameraModelId::kPinhole:
      case CameraModelId::kOpenCv:
      case CameraModelId::kFullOpenCv:
        in.focal_px = 0.5 * (p.at(0) + p.at(1));
        in.cx = p.at(2);
        in.cy = p.at(3);
        if (m != CameraModelId::kPinhole) {
          in.k1 = p.at(4);
          in.k2 = p.at(5);
          in.p1 = p.at(6);
          in.p2 = p.at(7);
        }
        if (m == CameraModelId::kFullOpenCv) in.k3 = p.at(8);
        break;
      default:
        throw std::runtime_error("camera model " + std::to_string(model) +
                                 " is not supported");
    }
  } catch (const std::out_of_range&) {
    throw std::runtime_error("camera model " + std::to_string(model) +
                             ": too few parameters (" +
                             std::to_string(p.size()) + ")");
  }
  return in;
}

}  // namespace obsfm
