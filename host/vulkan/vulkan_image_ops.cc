#include "host/vulkan/vulkan_image_ops.h"

#include <cstdlib>
#include <optional>

#include "downsample2x_spv.h"
#include "gaussian_blur_spv.h"
#include "host/vulkan/buffer.h"
#include "host/vulkan/command_buffer.h"
#include "host/vulkan/compute_pipeline.h"
#include "host/vulkan/device.h"
#include "host/vulkan/instance.h"
#include "host/vulkan/vulkan_error.h"
#include "image_kernels.h"  // shared numerics

namespace obsfm::vulkan {
namespace {

struct BlurPush {
  int32_t width, height, radius;
};
struct DownsamplePush {
  int32_t width, height;
};

uint32_t Groups(int n) {
  return static_cast<uint32_t>((n + OBSFM_IMAGE_GROUP_SIZE - 1) /
                               OBSFM_IMAGE_GROUP_SIZE);
}

class VulkanImageOps : public ImageOps {
 public:
  explicit VulkanImageOps(int index)
      : instance_(Instance::Create(ValidationRequested())) {
    const auto devices = DescribePhysicalDevices(instance_);
    if (index < 0 || index >= static_cast<int>(devices.size()) ||
        !devices[index].has_compute_queue) {
      throw VulkanError(
          "no Vulkan device " + std::to_string(index) + " with a compute queue",
          VK_ERROR_INITIALIZATION_FAILED);
    }
    device_.emplace(Device::Create(devices[index]));
    blur_rows_.emplace(ComputePipeline::Create(*device_, kGaussianBlurSpv,
                                               sizeof(kGaussianBlurSpv), 3,
                                               sizeof(BlurPush), {0}));
    blur_cols_.emplace(ComputePipeline::Create(*device_, kGaussianBlurSpv,
                                               sizeof(kGaussianBlurSpv), 3,
                                               sizeof(BlurPush), {1}));
    downsample_.emplace(ComputePipeline::Create(*device_, kDownsample2xSpv,
                                                sizeof(kDownsample2xSpv), 2,
                                                sizeof(DownsamplePush)));
    commands_.emplace(CommandBuffer::Create(*device_));
  }

  ComputeBackend backend() const override { return ComputeBackend::kVulkan; }
  std::string device_name() const override {
    return device_->info().name + " (Vulkan)";
  }

  cv::Mat GaussianBlur(const cv::Mat& image, double sigma) override {
    CheckFloatImage(image, "GaussianBlur");
    const std::vector<float> w = GaussianHalfKernel(sigma);
    const size_t bytes = image.total() * sizeof(float);
    commands_->Begin();
    Buffer src = Upload(image.ptr<float>(), bytes);
    Buffer weights = Upload(w.data(), w.size() * sizeof(float));
    Buffer tmp = Work(bytes), dst = Work(bytes);
    commands_->Barrier();
    const BlurPush push{image.cols, image.rows, static_cast<int>(w.size()) - 1};
    commands_->Dispatch(*blur_rows_,
                        blur_rows_->BindBuffers({&src, &tmp, &weights}), &push,
                        sizeof(push), Groups(image.cols), Groups(image.rows));
    commands_->Barrier();
    commands_->Dispatch(*blur_cols_,
                        blur_cols_->BindBuffers({&tmp, &dst, &weights}), &push,
                        sizeof(push), Groups(image.cols), Groups(image.rows));
    cv::Mat out(image.rows, image.cols, CV_32F);
    Finish(dst, out.ptr<float>(), bytes);
    blur_rows_->ResetSets();
    blur_cols_->ResetSets();
    return out;
  }

  cv::Mat Downsample2x(const cv::Mat& image) override {
    CheckFloatImage(image, "Downsample2x");
    cv::Mat out(OBSFM_HALF_SIZE(image.rows), OBSFM_HALF_SIZE(image.cols),
                CV_32F);
    commands_->Begin();
    Buffer src = Upload(image.ptr<float>(), image.total() * sizeof(float));
    const size_t out_bytes = out.total() * sizeof(float);
    Buffer dst = Work(out_bytes);
    commands_->Barrier();
    const DownsamplePush push{image.cols, image.rows};
    commands_->Dispatch(*downsample_, downsample_->BindBuffers({&src, &dst}),
                        &push, sizeof(push), Groups(out.cols),
                        Groups(out.rows));
    Finish(dst, out.ptr<float>(), out_bytes);
    downsample_->ResetSets();
    return out;
  }

 private:
  static bool ValidationRequested() {
    const char* v = std::getenv("OBSFM_VK_VALIDATION");
    return v && std::string(v) == "1";
  }

  // A buffer the kernels read: host-visible on a CPU device, else
  // device-local, filled by a copy from a staging buffer recorded now
  // (between Begin and the next Barrier).
  Buffer Upload(const void* data, size_t bytes) {
    if (device_->is_cpu()) {
      Buffer b = Buffer::Create(*device_, bytes, Buffer::Memory::kHostVisible);
      b.Write(data, bytes);
      return b;
    }
    Buffer staging =
        Buffer::Create(*device_, bytes, Buffer::Memory::kHostVisible);
    staging.Write(data, bytes);
    Buffer b = Buffer::Create(*device_, bytes, Buffer::Memory::kDeviceLocal);
    commands_->Copy(staging, b, bytes);
    staging_.push_back(std::move(staging));  // alive until the submission
    return b;
  }

  Buffer Work(size_t bytes) {
    return Buffer::Create(*device_, bytes,
                          device_->is_cpu() ? Buffer::Memory::kHostVisible
                                            : Buffer::Memory::kDeviceLocal);
  }

  // Submits, waits, and reads `result` back (through staging on a GPU).
  void Finish(const Buffer& result, float* out, size_t bytes) {
    std::optional<Buffer> readback;
    commands_->Barrier();
    if (!result.host_visible()) {
      readback.emplace(
          Buffer::Create(*device_, bytes, Buffer::Memory::kHostVisible));
      commands_->Copy(result, *readback, bytes);
      commands_->Barrier();
    }
    last_kernel_seconds_ = commands_->SubmitAndWait();
    (readback ? *readback : result).Read(out, bytes);
    staging_.clear();
  }

  Instance instance_;
  std::optional<Device> device_;
  std::optional<ComputePipeline> blur_rows_, blur_cols_, downsample_;
  std::optional<CommandBuffer> commands_;
  std::vector<Buffer> staging_;
};

}  // namespace

std::unique_ptr<ImageOps> CreateImageOps(int device_index) {
  return std::make_unique<VulkanImageOps>(device_index);
}

}  // namespace obsfm::vulkan
