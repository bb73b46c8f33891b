#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "obsfm/compute/backend.h"
#include "obsfm/compute/registry.h"
#include "obsfm/image/image_file.h"
#include "obsfm/scene/features.h"

namespace obsfm {

// SIFT options with COLMAP 3.8's defaults (SiftExtractionOptions).
struct SiftExtractionOptions {
  // Backend and device (`--backend`, `--device`; ComputeRegistry).
  ComputeRequest compute;
  // Larger images are downsampled for detection; keypoints are scaled back
  // to the original pixels.
  int max_image_size = 3200;
  // Limit on detected features before extra orientations are added: the
  // coarsest DoG levels are kept whole until the limit is passed.
  int max_num_features = 8192;
  int first_octave = -1;  // -1: the image is upsampled once
  int num_octaves = 4;
  int octave_resolution = 3;
  double peak_threshold = 0.02 / 3;
  double edge_threshold = 10.0;
  int max_num_orientations = 2;
  bool upright = false;
  // L1-root (RootSIFT), COLMAP's default; else L2.
  bool root_sift = true;
  // Octaves larger than this (octave pixels) are processed in tiles of this
  // size plus a margin, with the same features as the whole octave at once
  // but a bounded scale space (88 bytes a pixel); 0: whole octaves, as
  // COLMAP (1.9 GB for an image detected at 3200x1800).
  int tile_size = 1024;
  // The CPU path's scale space, gradients and descriptors by vectorised
  // loops (feature/vlfeat_dense.h) with VLFeat's values bit for bit; false:
  // VLFeat's own loops, several times slower.
  bool vectorized = true;

  void Check() const;  // throws std::invalid_argument
};

// Finds SIFT features in an 8-bit grey image. Backends implement Detect();
// Extract() handles downsampling for max_image_size.
class FeatureExtractor {
 public:
  virtual ~FeatureExtractor() = default;

  // The extractor of options.compute through `registry` (the program's
  // own by default): `auto` takes a GPU backend that implements SIFT, else
  // the CPU (VLFeat); an explicit backend that cannot serve throws
  // std::runtime_error saying why.
  static std::unique_ptr<FeatureExtractor> Create(
      const SiftExtractionOptions& options,
      const ComputeRegistry& registry = ComputeRegistry::Default());

  virtual ComputeBackend backend() const = 0;

  // Keypoints in COLMAP's pixel convention of `gray` (CV_8UC1) and their
  // uint8 descriptors, one row each. Returns the backend that produced
  // them: backend(), or kCpu where a GPU backend fell back for this image.
  ComputeBackend Extract(const cv::Mat& gray, FeatureKeypoints* keypoints,
                         FeatureDescriptors* descriptors) const;
  // The same for an image of `original` size given as `gray`, a smaller
  // decode of it no smaller than the detection size (DecodeReduction):
  // keypoints in the original's pixels.
  ComputeBackend Extract(const cv::Mat& gray, cv::Size original,
                         FeatureKeypoints* keypoints,
                         FeatureDescriptors* descriptors) const;

  // The largest reduction (1, 2, 4 or 8) at which an image of `original`
  // size can be decoded and still be downsampled, never upsampled, to the
  // detection size.
  int DecodeReduction(cv::Size original) const;

 protected:
  explicit FeatureExtractor(const SiftExtractionOptions& options)
      : options_(options) {}
  // Detection on an image no larger than max_image_size; returns the
  // backend that ran it.
  virtual ComputeBackend Detect(const cv::Mat& gray,
                                FeatureKeypoints* keypoints,
                                FeatureDescriptors* descriptors) const = 0;

  SiftExtractionOptions options_;
};

// The CPU path (VLFeat, as COLMAP 3.8 runs it), whatever options.compute
// says: the reference of the GPU backends and their fallback.
std::unique_ptr<FeatureExtractor> CreateVlfeatSiftExtractor(
    const SiftExtractionOptions& options);

// Margin (octave pixels) around a tile's core within which VLFeat's blur,
// refinement and descriptor windows reach: kept values equal the whole
// octave's.
int SiftTileMargin(const SiftExtractionOptions& options);

// Estimated peak memory of extracting one image of width x height pixels:
// decoding, the detection image, and the scale space of one tile (or of the
// whole first octave when untiled).
size_t EstimateSiftBytes(int width, int height,
                         const SiftExtractionOptions& options);

// An image as 8-bit grey the way COLMAP reads it (Rec. 709 luma). Throws
// InputError naming the file when it is not a readable image (see
// ReadImageFile: the pixel limit, truncation).
cv::Mat ReadGreyImage(const std::string& path,
                      const ImageReadOptions& options = {});
// The same from a decode at 1 / reduction of the file's size where it is a
// JPEG (ReadImageFileReduced); `stored` gets the file's size.
cv::Mat ReadGreyImage(const std::string& path, const ImageReadOptions& options,
                      int reduction, ImageFileInfo* stored);

}  // namespace obsfm
