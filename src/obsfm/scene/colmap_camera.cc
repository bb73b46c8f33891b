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
      case CameraModelId::kRadial:
        in.focal_px = p.at(0);
        in.cx = p.at(1);
        in.cy = p.at(2);
        if (m != CameraModelId::kSimplePinhole) in.k1 = p.at(3);
        if (m == CameraModelId::kRadial) in.k2 = p.at(4);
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
        if (m == CameraModelId::kFullOpenCv) {
          in.k3 = p.at(8);
          // The rational model's denominator: no term of ours holds it.
          if (p.at(9) != 0 || p.at(10) != 0 || p.at(11) != 0) {
            throw std::runtime_error(
                "camera model 6 (FULL_OPENCV): k4, k5, k6 (the rational "
                "model) are not supported");
          }
        }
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

namespace {

const std::pair<CameraModelId, const char*> kModelNames[] = {
    {CameraModelId::kSimplePinhole, "SIMPLE_PINHOLE"},
    {CameraModelId::kPinhole, "PINHOLE"},
    {CameraModelId::kSimpleRadial, "SIMPLE_RADIAL"},
    {CameraModelId::kRadial, "RADIAL"},
    {CameraModelId::kOpenCv, "OPENCV"},
    {CameraModelId::kFullOpenCv, "FULL_OPENCV"}};

}  // namespace

CameraModelId SimplestColmapModel(const CameraIntrinsics& in) {
  if (in.k3 != 0) return CameraModelId::kFullOpenCv;
  if (in.p1 != 0 || in.p2 != 0) return CameraModelId::kOpenCv;
  if (in.k2 != 0) return CameraModelId::kRadial;
  return CameraModelId::kSimpleRadial;
}

CameraModelId ExportColmapModel(const CameraIntrinsics& in, int preferred) {
  for (const std::string& name : ColmapModelNames()) {
    const CameraModelId model = *ColmapModelFromName(name);
    if (static_cast<int>(model) != preferred) continue;
    try {
      ColmapParams(model, in);
      return model;
    } catch (const std::invalid_argument&) {
      break;  // cannot hold the refined camera
    }
  }
  return SimplestColmapModel(in);
}

std::vector<double> ColmapParams(CameraModelId model,
                                 const CameraIntrinsics& in) {
  const auto refuse = [&](const char* term) {
    throw std::invalid_argument(std::string("the COLMAP camera model ") +
                                ColmapModelName(model) + " cannot hold " +
                                term + " (use a larger model or auto)");
  };
  const bool pinhole = model == CameraModelId::kSimplePinhole ||
                       model == CameraModelId::kPinhole;
  if (pinhole && in.k1 != 0) refuse("k1");
  if ((pinhole || model == CameraModelId::kSimpleRadial) && in.k2 != 0) {
    refuse("k2");
  }
  if (model != CameraModelId::kOpenCv && model != CameraModelId::kFullOpenCv &&
      (in.p1 != 0 || in.p2 != 0)) {
    refuse("tangential distortion p1, p2");
  }
  if (model != CameraModelId::kFullOpenCv && in.k3 != 0) refuse("k3");
  const double f = in.focal_px;
  switch (model) {
    case CameraModelId::kSimplePinhole:
      return {f, in.cx, in.cy};
    case CameraModelId::kPinhole:
      return {f, f, in.cx, in.cy};
    case CameraModelId::kSimpleRadial:
      return {f, in.cx, in.cy, in.k1};
    case CameraModelId::kRadial:
      return {f, in.cx, in.cy, in.k1, in.k2};
    case CameraModelId::kOpenCv:
      return {f, f, in.cx, in.cy, in.k1, in.k2, in.p1, in.p2};
    case CameraModelId::kFullOpenCv:
      return {f, f, in.cx, in.cy, in.k1, in.k2, in.p1, in.p2, in.k3, 0, 0, 0};
  }
  throw std::invalid_argument("unknown COLMAP camera model");
}

const char* ColmapModelName(CameraModelId model) {
  for (const auto& [id, name] : kModelNames) {
    if (id == model) return name;
  }
  return "?";
}

std::optional<CameraModelId> ColmapModelFromName(const std::string& name) {
  for (const auto& [id, text] : kModelNames) {
    if (name == text) return id;
  }
  return std::nullopt;
}

std::vector<std::string> ColmapModelNames() {
  std::vector<std::string> names;
  for (const auto& [id, name] : kModelNames) names.push_back(name);
  return names;
}

}  // namespace obsfm
