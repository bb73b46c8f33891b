#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "obsfm/compute/backend.h"
#include "obsfm/compute/registry.h"

namespace obsfm {

// Float image operations of the SIFT pyramid on a compute backend. The CPU
// code here; the Vulkan and OpenCL ones in host/ (the SIFT kernels of
// shaders/include/sift_kernels.h), reached through the registry
// (CreateImageOps).
class ImageOps {
 public:
  virtual ~ImageOps() = default;
  virtual ComputeBackend backend() const = 0;
  virtual std::string device_name() const = 0;

  // VLFeat's separable Gaussian blur of a CV_32FC1 image (columns, then
  // rows), borders clamped, with GaussianKernel(sigma). sigma > 0.
  virtual cv::Mat GaussianBlur(const cv::Mat& image, double sigma) = 0;
  // Every other pixel from (0, 0): ((w + 1) / 2) x ((h + 1) / 2).
  virtual cv::Mat Downsample2x(const cv::Mat& image) = 0;

  // Seconds the device spent in the last operation's kernels (GPU
  // timestamps), or the wall time of the CPU path.
  double last_kernel_seconds() const { return last_kernel_seconds_; }

 protected:
  double last_kernel_seconds_ = 0;
};

// VLFeat's Gaussian (_vl_sift_smooth): 2 r + 1 weights for offsets -r..r,
// r = max(1, ceil(4 sigma)), computed in float as VLFeat does, bit for bit:
// the one kernel every backend and the SIFT use. Throws
// std::invalid_argument for sigma <= 0.
std::vector<float> GaussianKernel(double sigma);

// What an ImageOps backend is made with (nothing to choose yet).
struct ImageOpsOptions {
  void Check() const {}  // every value is valid
};

// The native CPU path (OpenCV's separable filter: fast, multi-threaded).
std::unique_ptr<ImageOps> CreateCpuImageOps();

// ImageOps on the backend and device of `request` (ComputeRegistry's rules;
// under auto the CPU path on CPU-only machines, the fastest there in
// tools/bench/bench_blur).
std::unique_ptr<ImageOps> CreateImageOps(
    const ComputeRequest& request,
    const ComputeRegistry& registry = ComputeRegistry::Default());

// Plain loops with the kernels' exact indexing and summation order: the
// reference of the parity tests.
cv::Mat ReferenceGaussianBlur(const cv::Mat& image, double sigma);
cv::Mat ReferenceDownsample2x(const cv::Mat& image);

// Checks that an image is CV_32FC1 and continuous; throws otherwise.
void CheckFloatImage(const cv::Mat& image, const char* what);

}  // namespace obsfm
