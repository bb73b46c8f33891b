#include "obsfm/feature/image_extraction.h"

#include <fmt/format.h>

#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"

namespace obsfm {
namespace {

// Why one image cannot use its camera ("" when it can).
std::string SizeProblem(const cv::Mat& grey, const ExpectedCamera& camera) {
  if (grey.cols < 16 || grey.rows < 16) {
    return fmt::format("too small ({} x {} px)", grey.cols, grey.rows);
  }
  if (grey.cols != camera.width || grey.rows != camera.height) {
    return fmt::format("{} x {} px, not the {} x {} px of camera \"{}\"",
                       grey.cols, grey.rows, camera.width, camera.height,
                       EchoText(camera.id, 40));
  }
  return "";
}

}  // namespace

ExtractedImage ExtractImage(const FeatureExtractor& extractor,
                            const std::string& path,
                            const ImageReadOptions& read,
                            const ExpectedCamera& camera) {
  ExtractedImage e;
  cv::Mat grey;
  try {
    grey = ReadGreyImage(path, read);
    e.fingerprint = ImageFileFingerprint(path);
  } catch (const InputError& error) {
    e.skip = error.message();
    return e;
  }
  e.skip = SizeProblem(grey, camera);
  e.extractor_backend = BackendName(extractor.backend());
  if (e.skip.empty()) {
    e.backend = extractor.Extract(grey, &e.keypoints, &e.descriptors);
    // A GPU backend that left this image to the CPU path (auto's split by
    // size reports kCpu itself: not a fallback).
    e.cpu_fallback = extractor.backend() != ComputeBackend::kCpu &&
                     e.backend == ComputeBackend::kCpu;
  }
  return e;
}

}  // namespace obsfm
