#include "obsfm/scene/two_view_geometry.h"

#include <stdexcept>

namespace obsfm {

void CheckImageId(int64_t id) {
  if (id < 0 || id >= kMaxImageId) {
    throw std::invalid_argument("image id out of COLMAP's range");
  }
}

uint64_t ImagePairId(int64_t image_id1, int64_t image_id2) {
  CheckImageId(image_id1);
  CheckImageId(image_id2);
  if (image_id1 > image_id2) std::swap(image_id1, image_id2);
  return static_cast<uint64_t>(kMaxImageId) * image_id1 + image_id2;
}

std::pair<int64_t, int64_t> ImagesOfPairId(uint64_t pair_id) {
  const int64_t id2 = static_cast<int64_t>(pair_id % kMaxImageId);
  const int64_t id1 = static_cast<int64_t>((pair_id - id2) / kMaxImageId);
  return {id1, id2};
}

TwoViewConfig TwoViewConfigFromCode(int64_t code) {
  if (code < 0 || code > static_cast<int64_t>(TwoViewConfig::kMultiple)) {
    return TwoViewConfig::kUndefined;
  }
  return static_cast<TwoViewConfig>(code);
}

std::string TwoViewConfigName(TwoViewConfig config) {
  switch (config) {
    case TwoViewConfig::kUndefined:
      return "UNDEFINED";
    case TwoViewConfig::kDegenerate:
      return "DEGENERATE";
    case TwoViewConfig::kCalibrated:
      return "CALIBRATED";
    case TwoViewConfig::kUncalibrated:
      return "UNCALIBRATED";
    case TwoViewConfig::kPlanar:
      return "PLANAR";
    case TwoViewConfig::kPanoramic:
      return "PANORAMIC";
    case TwoViewConfig::kPlanarOrPanoramic:
      return "PLANAR_OR_PANORAMIC";
    case TwoViewConfig::kWatermark:
      return "WATERMARK";
    case TwoViewConfig::kMultiple:
      return "MULTIPLE";
  }
  return "UNDEFINED";
}

bool IsUsableTwoViewConfig(TwoViewConfig config) {
  switch (config) {
    case TwoViewConfig::kCalibrated:
    case TwoViewConfig::kUncalibrated:
    case TwoViewConfig::kPlanar:
    case TwoViewConfig::kPanoramic:
    case TwoViewConfig::kPlanarOrPanoramic:
      return true;
    default:
      return false;
  }
}

}  // namespace obsfm
