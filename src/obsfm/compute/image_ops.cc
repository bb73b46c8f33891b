#include "obsfm/compute/image_ops.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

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
    std::vector<float> weights = GaussianKernel(sigma);
    const cv::Mat kernel(static_cast<int>(weights.size()), 1, CV_32F,
                         weights.data());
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

std::vector<float> GaussianKernel(double sigma) {
  if (!(sigma > 0) || !std::isfinite(sigma)) {
    throw std::invalid_argument("blur sigma must be > 0");
  }
  const int radius = std::max(static_cast<int>(std::ceil(4.0 * sigma)), 1);
  std::vector<float> filter(2 * radius + 1);
  float acc = 0;
  for (int j = 0; j < 2 * radius + 1; ++j) {
    const float d = static_cast<float>(j - radius) / static_cast<float>(sigma);
    filter[j] = static_cast<float>(std::exp(-0.5 * (d * d)));
    acc += filter[j];
  }
  for (float& w : filter) w /= acc;
  return filter;
}

void CheckFloatImage(const cv::Mat& image, const char* what) {
  if (image.type() != CV_32FC1 || !image.isContinuous() || image.empty()) {
    throw std::invalid_argument(std::string(what) +
                                ": expects a continuous CV_32FC1 image");
  }
}

cv::Mat ReferenceGaussianBlur(const cv::Mat& image, double sigma) {
  CheckFloatImage(image, "GaussianBlur");
  const std::vector<float> w = GaussianKernel(sigma);
  const int r = static_cast<int>(w.size()) / 2;
  const int width = image.cols, height = image.rows;
  cv::Mat tmp(height, width, CV_32F), out(height, width, CV_32F);
  auto clamp = [](int i, int n) { return std::clamp(i, 0, n - 1); };
  // vl_imconvcol_vf twice: columns, then rows; taps -r..r in order.
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      float sum = 0.0f;
      for (int k = -r; k <= r; ++k) {
        sum += image.at<float>(clamp(y + k, height), x) * w[r - k];
      }
      tmp.at<float>(y, x) = sum;
    }
  }
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      float sum = 0.0f;
      for (int k = -r; k <= r; ++k) {
        sum += tmp.at<float>(y, clamp(x + k, width)) * w[r - k];
      }
      out.at<float>(y, x) = sum;
    }
  }
  return out;
}

cv::Mat ReferenceDownsample2x(const cv::Mat& image) {
  CheckFloatImage(image, "Downsample2x");
  const int width = image.cols;
  cv::Mat out((image.rows + 1) / 2, (width + 1) / 2, CV_32F);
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
