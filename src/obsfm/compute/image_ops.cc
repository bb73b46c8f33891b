#include "obsfm/compute/image_ops.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "image_kernels.h"  // shaders/include: the shared numerics
#include "obsfm/util/timer.h"

namespace obsfm {
namespace {

class CpuImageOps : public ImageOps {
 public:
  ComputeBackend backend() const override { return ComputeBackend::kCpu; }
  std::string device_name() const override { return "CPU (native, OpenCV)"; }

  // OpenCV's vectorised, multi-threaded separable filter with the same
  // kernel and border (agrees with the reference within 1e-5, tested).
  cv::Mat GaussianBlur(const cv::Mat& image, double sigma) override {
    CheckFloatImage(image, "GaussianBlur");
    Timer timer;
    const std::vector<float> half = GaussianHalfKernel(sigma);
    const int r = static_cast<int>(half.size()) - 1;
    cv::Mat kernel(2 * r + 1, 1, CV_32F);
    for (int k = 0; k <= r; ++k) {
      kernel.at<float>(r + k) = kernel.at<float>(r - k) = half[k];
    }
    cv::Mat out;
    cv::sepFilter2D(image, out, CV_32F, kernel, kernel, cv::Point(-1, -1), 0,
                    cv::BORDER_REPLICATE);
    last_kernel_seconds_ = timer.ElapsedSeconds();
    return out;
  }

  cv::Mat Downsample2x(const cv::Mat& image) override {
    Timer timer;
    cv::Mat out = ReferenceDownsample2x(image);
    last_kernel_seconds_ = timer.ElapsedSeconds();
    return out;
  }
};

}  // namespace

std::vector<float> GaussianHalfKernel(double sigma) {
  if (!(sigma > 0) || !std::isfinite(sigma)) {
    throw std::invalid_argument("blur sigma must be > 0");
  }
  const int radius = std::min<int>(OBSFM_BLUR_MAX_RADIUS,
                                   static_cast<int>(std::ceil(4.0 * sigma)));
  std::vector<double> w(radius + 1);
  double sum = 0;
  for (int k = 0; k <= radius; ++k) {
    w[k] = std::exp(-0.5 * k * k / (sigma * sigma));
    sum += k == 0 ? w[k] : 2 * w[k];
  }
  std::vector<float> out(radius + 1);
  for (int k = 0; k <= radius; ++k) out[k] = static_cast<float>(w[k] / sum);
  return out;
}

void CheckFloatImage(const cv::Mat& image, const char* what) {
  if (image.type() != CV_32FC1 || !image.isContinuous() || image.empty()) {
    throw std::invalid_argument(std::string(what) +
                                ": expects a continuous CV_32FC1 image");
  }
}

cv::Mat ReferenceGaussianBlur(const cv::Mat& image, double sigma) {
  CheckFloatImage(image, "GaussianBlur");
  const std::vector<float> w = GaussianHalfKernel(sigma);
  const int r = static_cast<int>(w.size()) - 1;
  const int width = image.cols, height = image.rows;
  cv::Mat tmp(height, width, CV_32F), out(height, width, CV_32F);
  const float* src = image.ptr<float>();
  float* t = tmp.ptr<float>();
  float* dst = out.ptr<float>();
  // The same loops, clamping and summation order as the kernels.
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      float sum = 0.0f;
      for (int k = -r; k <= r; ++k) {
        sum +=
            w[std::abs(k)] * src[y * width + OBSFM_CLAMP_INDEX(x + k, width)];
      }
      t[y * width + x] = sum;
    }
  }
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      float sum = 0.0f;
      for (int k = -r; k <= r; ++k) {
        sum += w[std::abs(k)] * t[OBSFM_CLAMP_INDEX(y + k, height) * width + x];
      }
      dst[y * width + x] = sum;
    }
  }
  return out;
}

cv::Mat ReferenceDownsample2x(const cv::Mat& image) {
  CheckFloatImage(image, "Downsample2x");
  const int width = image.cols;
  cv::Mat out(OBSFM_HALF_SIZE(image.rows), OBSFM_HALF_SIZE(width), CV_32F);
  for (int y = 0; y < out.rows; ++y) {
    for (int x = 0; x < out.cols; ++x) {
      out.at<float>(y, x) = image.ptr<float>()[(2 * y) * width + 2 * x];
    }
  }
  return out;
}

std::unique_ptr<ImageOps> CreateCpuImageOps() {
  return std::make_unique<CpuImageOps>();
}

std::unique_ptr<ImageOps> CreateImageOps(const ComputeRequest& request,
                                         const ComputeRegistry& registry) {
  return registry.Create<ImageOps, ImageOpsOptions>(
      request, "image operations", ImageOpsOptions{},
      [](const ImageOpsOptions&) { return CreateCpuImageOps(); });
}

}  // namespace obsfm
