#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "obsfm/compute/backend.h"
#include "obsfm/compute/registry.h"

namespace obsfm {

// Float image operations of the SIFT pyramid on a compute backend. The CPU
// code here; the Vulkan and OpenCL ones in host/, reached through the
// registry (CreateImageOps). All share the numerics of
// shaders/include/image_kernels.h.
class ImageOps {
 public:
  virtual ~ImageOps() = default;
  virtual ComputeBackend backend() const = 0;
  virtual std::string device_name() const = 0;

  // Separable Gaussian blur of a CV_32FC1 image (rows, then columns),
  // borders clamped, with GaussianHalfKernel(sigma). sigma > 0.
  virtual cv::Mat GaussianBlur(const cv::Mat& image, double sigma) = 0;
  // Every other pixel from (0, 0): ((w + 1) / 2) x ((h + 1) / 2).
  virtual cv::Mat Downsample2x(const cv::Mat& image) = 0;

  // Seconds the device spent in the last operation's kernels (GPU
  // timestamps), or the wall time of the CPU path.
  double last_kernel_seconds() const { return last_kernel_seconds_; }

 protected:
  double last_kernel_seconds_ = 0;
};

// Weights w[0..r] of a normalised Gaussian, w[k] for offsets +-k, radius
// r = ceil(4 sigma) (at most OBSFM_BLUR_MAX_RADIUS): the one kernel every
// backend uses. Throws std::invalid_argument for sigma <= 0.
std::vector<float> GaussianHalfKernel(double sigma);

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
