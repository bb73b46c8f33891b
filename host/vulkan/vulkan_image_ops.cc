#include "vulkan/vulkan_image_ops.h"

#include <cstdlib>
#include <optional>

#include "downsample2x_spv.h"
#include "gaussian_blur_spv.h"
#include "image_kernels.h"  // shared numerics
#include "vulkan/buffer.h"
#include "vulkan/command_buffer.h"
#include "vulkan/compute_pipeline.h"
#include "vulkan/device.h"
#include "vulkan/instance.h"
#include "vulkan/vulkan_error.h"

namespace obsfm {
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
  explicit VulkanImageOps(const std::string& request)
      : instance_(vk::Instance::Create(ValidationRequested())) {
    const auto devices = vk::DescribePhysicalDevices(instance_);
    const int index = vk::ChooseDevice(devices, request);
    if (index < 0) {
      throw vk::VulkanError(request.empty()
                                ? "no Vulkan device with a compute queue"
                                : "no Vulkan device \"" + request + "\"",
                            VK_ERROR_INITIALIZATION_FAILED);
    }
    device_.emplace(vk::Device::Create(devices[index]));
    blur_rows_.emplace(vk::ComputePipeline::Create(*device_, kGaussianBlurSpv,
                                                   sizeof(kGaussianBlurSpv), 3,
                                                   sizeof(BlurPush), {0}));
    blur_cols_.emplace(vk::ComputePipeline::Create(*device_, kGaussianBlurSpv,
                                                   sizeof(kGaussianBlurSpv), 3,
                                                   sizeof(BlurPush), {1}));
    downsample_.emplace(vk::ComputePipeline::Create(*device_, kDownsample2xSpv,
                                                    sizeof(kDownsample2xSpv), 2,
                                                    sizeof(DownsamplePush)));
    commands_.emplace(vk::CommandBuffer::Create(*device_));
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
    vk::Buffer src = Upload(image.ptr<float>(), bytes);
    vk::Buffer weights = Upload(w.data(), w.size() * sizeof(float));
    vk::Buffer tmp = Work(bytes), dst = Work(bytes);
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
    vk::Buffer src = Upload(image.ptr<float>(), image.total() * sizeof(float));
    const size_t out_bytes = out.total() * sizeof(float);
    vk::Buffer dst = Work(out_bytes);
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
  vk::Buffer Upload(const void* data, size_t bytes) {
    if (device_->is_cpu()) {
      vk::Buffer b =
          vk::Buffer::Create(*device_, bytes, vk::Buffer::Memory::kHostVisible);
      b.Write(data, bytes);
      return b;
    }
    vk::Buffer staging =
        vk::Buffer::Create(*device_, bytes, vk::Buffer::Memory::kHostVisible);
    staging.Write(data, bytes);
    vk::Buffer b =
        vk::Buffer::Create(*device_, bytes, vk::Buffer::Memory::kDeviceLocal);
    commands_->Copy(staging, b, bytes);
    staging_.push_back(std::move(staging));  // alive until the submission
    return b;
  }

  vk::Buffer Work(size_t bytes) {
    return vk::Buffer::Create(*device_, bytes,
                              device_->is_cpu()
                                  ? vk::Buffer::Memory::kHostVisible
                                  : vk::Buffer::Memory::kDeviceLocal);
  }

  // Submits, waits, and reads `result` back (through staging on a GPU).
  void Finish(const vk::Buffer& result, float* out, size_t bytes) {
    std::optional<vk::Buffer> readback;
    commands_->Barrier();
    if (!result.host_visible()) {
      readback.emplace(vk::Buffer::Create(*device_, bytes,
                                          vk::Buffer::Memory::kHostVisible));
      commands_->Copy(result, *readback, bytes);
      commands_->Barrier();
    }
    last_kernel_seconds_ = commands_->SubmitAndWait();
    (readback ? *readback : result).Read(out, bytes);
    staging_.clear();
  }

  vk::Instance instance_;
  std::optional<vk::Device> device_;
  std::optional<vk::ComputePipeline> blur_rows_, blur_cols_, downsample_;
  std::optional<vk::CommandBuffer> commands_;
  std::vector<vk::Buffer> staging_;
};

}  // namespace

std::unique_ptr<ImageOps> CreateVulkanImageOps(const std::string& device) {
  return std::make_unique<VulkanImageOps>(device);
}

}  // namespace obsfm
