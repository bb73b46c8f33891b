#include "obsfm/feature/image_extraction.h"

#include <fmt/format.h>

#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"

namespace obsfm {
namespace {

// Why one image cannot use its camera ("" when it can).
std::string SizeProblem(const ImageFileInfo& size,
                        const ExpectedCamera& camera) {
  if (size.width < 16 || size.height < 16) {
    return fmt::format("too small ({} x {} px)", size.width, size.height);
  }
  if (size.width != camera.width || size.height != camera.height) {
    return fmt::format("{} x {} px, not the {} x {} px of camera \"{}\"",
                       size.width, size.height, camera.width, camera.height,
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
  ImageFileInfo stored;
  try {
    // The camera's size is the file's: a JPEG larger than the detection
    // size is decoded smaller in the first place.
    const int reduction =
        extractor.DecodeReduction(cv::Size(camera.width, camera.height));
    grey = ReadGreyImage(path, read, reduction, &stored);
    e.fingerprint = ImageFileFingerprint(path);
  } catch (const InputError& error) {
    e.skip = error.message();
    return e;
  }
  e.skip = SizeProblem(stored, camera);
  e.extractor_backend = BackendName(extractor.backend());
  if (e.skip.empty()) {
    e.backend = extractor.Extract(grey, cv::Size(stored.width, stored.height),
                                  &e.keypoints, &e.descriptors);
    // A GPU backend that left this image to the CPU path (auto's split by
    // size reports kCpu itself: not a fallback).
    e.cpu_fallback = extractor.backend() != ComputeBackend::kCpu &&
                     e.backend == ComputeBackend::kCpu;
  }
  return e;
}

}  // namespace obsfm
