#include "host/opencl/opencl_image_ops.h"

#include <fmt/format.h>

#include <optional>
#include <stdexcept>

#include "downsample2x_cl.h"
#include "gaussian_blur_cl.h"
#include "host/opencl/opencl_devices.h"
#include "host/opencl/program_cache.h"
#include "image_kernels.h"  // shared numerics

namespace obsfm::opencl {
namespace {

cl::NDRange Global(int width, int height) {
  auto up = [](int n) {
    return static_cast<size_t>((n + OBSFM_IMAGE_GROUP_SIZE - 1) /
                               OBSFM_IMAGE_GROUP_SIZE * OBSFM_IMAGE_GROUP_SIZE);
  };
  return cl::NDRange(up(width), up(height));
}

class OpenClImageOps : public ImageOps {
 public:
  explicit OpenClImageOps(int index) {
    std::string why;
    const auto devices = ListOpenClDevices(&why);
    if (devices.empty()) throw std::runtime_error("OpenCL: " + why);
    if (index < 0 || index >= static_cast<int>(devices.size())) {
      throw std::runtime_error("OpenCL: no device " + std::to_string(index));
    }
    info_ = devices[index];
    try {
      context_ = cl::Context(info_.device);
      queue_ =
          cl::CommandQueue(context_, info_.device, CL_QUEUE_PROFILING_ENABLE);
      cache_.emplace(context_, info_.device);
      blur_rows_ =
          cl::Kernel(cache_->Get(kGaussianBlurCl, "-DAXIS=0"), "gaussian_blur");
      blur_cols_ =
          cl::Kernel(cache_->Get(kGaussianBlurCl, "-DAXIS=1"), "gaussian_blur");
      downsample_ =
          cl::Kernel(cache_->Get(kDownsample2xCl, ""), "downsample2x");
    } catch (const cl::Error& e) {
      throw std::runtime_error(
          fmt::format("OpenCL: {} failed ({})", e.what(), e.err()));
    }
  }

  ComputeBackend backend() const override { return ComputeBackend::kOpenCl; }
  std::string device_name() const override {
    return info_.name + " (OpenCL, " + info_.platform + ")";
  }

  cv::Mat GaussianBlur(const cv::Mat& image, double sigma) override {
    CheckFloatImage(image, "GaussianBlur");
    const std::vector<float> w = GaussianHalfKernel(sigma);
    const size_t bytes = image.total() * sizeof(float);
    cv::Mat out(image.rows, image.cols, CV_32F);
    try {
      cl::Buffer src(context_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes,
                     const_cast<float*>(image.ptr<float>()));
      cl::Buffer weights(context_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                         w.size() * sizeof(float),
                         const_cast<float*>(w.data()));
      cl::Buffer tmp(context_, CL_MEM_READ_WRITE, bytes);
      cl::Buffer dst(context_, CL_MEM_WRITE_ONLY, bytes);
      const int radius = static_cast<int>(w.size()) - 1;
      cl::Event e1, e2;
      SetBlurArgs(blur_rows_, src, tmp, weights, image.cols, image.rows,
                  radius);
      queue_.enqueueNDRangeKernel(blur_rows_, cl::NullRange,
                                  Global(image.cols, image.rows), Local(),
                                  nullptr, &e1);
      SetBlurArgs(blur_cols_, tmp, dst, weights, image.cols, image.rows,
                  radius);
      queue_.enqueueNDRangeKernel(blur_cols_, cl::NullRange,
                                  Global(image.cols, image.rows), Local(),
                                  nullptr, &e2);
      queue_.enqueueReadBuffer(dst, CL_TRUE, 0, bytes, out.ptr<float>());
      last_kernel_seconds_ = Seconds(e1) + Seconds(e2);
    } catch (const cl::Error& e) {
      throw std::runtime_error(
          fmt::format("OpenCL blur: {} failed ({})", e.what(), e.err()));
    }
    return out;
  }

  cv::Mat Downsample2x(const cv::Mat& image) override {
    CheckFloatImage(image, "Downsample2x");
    cv::Mat out(OBSFM_HALF_SIZE(image.rows), OBSFM_HALF_SIZE(image.cols),
                CV_32F);
    try {
      cl::Buffer src(context_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                     image.total() * sizeof(float),
                     const_cast<float*>(image.ptr<float>()));
      cl::Buffer dst(context_, CL_MEM_WRITE_ONLY, out.total() * sizeof(float));
      downsample_.setArg(0, src);
      downsample_.setArg(1, dst);
      downsample_.setArg(2, image.cols);
      downsample_.setArg(3, image.rows);
      cl::Event e;
      queue_.enqueueNDRangeKernel(downsample_, cl::NullRange,
                                  Global(out.cols, out.rows), Local(), nullptr,
                                  &e);
      queue_.enqueueReadBuffer(dst, CL_TRUE, 0, out.total() * sizeof(float),
                               out.ptr<float>());
      last_kernel_seconds_ = Seconds(e);
    } catch (const cl::Error& e) {
      throw std::runtime_error(
          fmt::format("OpenCL downsample: {} failed ({})", e.what(), e.err()));
    }
    return out;
  }

  const ProgramCache& cache() const { return *cache_; }

 private:
  static cl::NDRange Local() {
    return cl::NDRange(OBSFM_IMAGE_GROUP_SIZE, OBSFM_IMAGE_GROUP_SIZE);
  }
  static double Seconds(const cl::Event& e) {
    return (e.getProfilingInfo<CL_PROFILING_COMMAND_END>() -
            e.getProfilingInfo<CL_PROFILING_COMMAND_START>()) *
           1e-9;
  }
  static void SetBlurArgs(cl::Kernel& k, const cl::Buffer& src,
                          const cl::Buffer& dst, const cl::Buffer& weights,
                          int width, int height, int radius) {
    k.setArg(0, src);
    k.setArg(1, dst);
    k.setArg(2, weights);
    k.setArg(3, width);
    k.setArg(4, height);
    k.setArg(5, radius);
  }

  OpenClDeviceInfo info_;
  cl::Context context_;
  cl::CommandQueue queue_;
  std::optional<ProgramCache> cache_;
  cl::Kernel blur_rows_, blur_cols_, downsample_;
};

}  // namespace

std::unique_ptr<ImageOps> CreateImageOps(int device_index) {
  return std::make_unique<OpenClImageOps>(device_index);
}

}  // namespace obsfm::opencl
