#include "host/vulkan/vulkan_kernel_device.h"

#include <spdlog/spdlog.h>

#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <vector>

#include "compact_count_spv.h"
#include "compact_scan_spv.h"
#include "compact_write_spv.h"
#include "host/vulkan/buffer.h"
#include "host/vulkan/command_buffer.h"
#include "host/vulkan/compute_pipeline.h"
#include "host/vulkan/device.h"
#include "host/vulkan/instance.h"
#include "host/vulkan/vulkan_error.h"
#include "match_scan_dot4_spv.h"
#include "match_scan_spv.h"
#include "sift_blur_spv.h"
#include "sift_crop_spv.h"
#include "sift_descriptor_spv.h"
#include "sift_dog_spv.h"
#include "sift_downsample_spv.h"
#include "sift_extrema_spv.h"
#include "sift_finish_spv.h"
#include "sift_gradient_spv.h"
#include "sift_ingest_spv.h"
#include "sift_orientation_spv.h"
#include "sift_probe_spv.h"
#include "sift_refine_spv.h"

namespace obsfm::vulkan {
namespace {

using gpu::Kernel;

struct Module {
  const uint32_t* words;
  size_t bytes;
  uint32_t buffers;
};

template <size_t N>
constexpr Module M(const uint32_t (&spv)[N], uint32_t buffers) {
  return {spv, sizeof(spv), buffers};
}

// In gpu::Kernel order, with each kernel's number of buffers.
const Module kModules[gpu::kNumKernels] = {
    M(kSiftIngestSpv, 3),   M(kSiftCropSpv, 2),        M(kSiftBlurSpv, 3),
    M(kSiftDogSpv, 2),      M(kSiftExtremaSpv, 2),     M(kSiftRefineSpv, 4),
    M(kSiftGradientSpv, 2), M(kSiftOrientationSpv, 6), M(kSiftDescriptorSpv, 7),
    M(kSiftFinishSpv, 2),   M(kSiftDownsampleSpv, 2),  M(kCompactCountSpv, 2),
    M(kCompactScanSpv, 2),  M(kCompactWriteSpv, 3),    M(kSiftProbeSpv, 3),
    M(kMatchScanSpv, 4)};

// Whether the matching kernel takes OpUDot: OBSFM_VK_INTEGER_DOT=1 wherever
// the device has it (the tests, on emulating drivers), 0 never; unset (or
// another value, with a warning), where the device runs it in hardware.
bool UseIntegerDot(const PhysicalDeviceInfo& info) {
  const char* env = std::getenv("OBSFM_VK_INTEGER_DOT");
  const std::string flag = env ? env : "";
  if (flag == "0") return false;
  if (flag == "1") return info.integer_dot_product;
  if (!flag.empty()) {
    spdlog::warn(
        "OBSFM_VK_INTEGER_DOT={} is neither 0 nor 1; the integer dot product "
        "is used where {} accelerates it",
        flag, info.name);
  }
  return info.integer_dot_accelerated;
}

// Descriptor sets a pipeline may use between two submissions.
constexpr uint32_t kSetsPerSubmission = 1024;

class VulkanKernelDevice : public gpu::KernelDevice {
 public:
  explicit VulkanKernelDevice(int index)
      : instance_(Instance::Create(
            std::getenv("OBSFM_VK_VALIDATION") &&
            std::string(std::getenv("OBSFM_VK_VALIDATION")) == "1")) {
    const auto devices = DescribePhysicalDevices(instance_);
    if (index < 0 || index >= static_cast<int>(devices.size()) ||
        !devices[index].has_compute_queue) {
      throw VulkanError(
          "no Vulkan device " + std::to_string(index) + " with a compute queue",
          VK_ERROR_INITIALIZATION_FAILED);
    }
    device_.emplace(
        Device::Create(devices[index], UseIntegerDot(devices[index])));
    for (int k = 0; k < gpu::kNumKernels; ++k) {
      const Module m = k == static_cast<int>(Kernel::kMatchScan) &&
                               device_->integer_dot_product()
                           ? M(kMatchScanDot4Spv, 4)
                           : kModules[k];
      try {
        pipelines_.push_back(ComputePipeline::Create(*device_, m.words, m.bytes,
                                                     m.buffers, 128, {},
                                                     kSetsPerSubmission));
      } catch (const std::exception& e) {
        throw std::runtime_error(
            std::string("shaders/") +
            (k >= static_cast<int>(Kernel::kMatchScan) ? "match" : "sift") +
            ".comp (" + gpu::KernelName(static_cast<Kernel>(k)) +
            "): " + e.what());
      }
    }
    commands_.emplace(CommandBuffer::Create(*device_, kSetsPerSubmission));
  }

  ComputeBackend backend() const override { return ComputeBackend::kVulkan; }
  std::string name() const override {
    return device_->info().name + " (Vulkan)";
  }
  bool is_cpu() const override { return device_->is_cpu(); }
  bool integer_dot_product() const override {
    return device_->integer_dot_product();
  }
  uint64_t max_buffer_bytes() const override {
    return device_->info().max_storage_buffer_range;
  }

  BufferId Create(size_t bytes) override {
    Allocated(bytes);
    buffers_.push_back(Buffer::Create(*device_, bytes,
                                      device_->is_cpu()
                                          ? Buffer::Memory::kHostVisible
                                          : Buffer::Memory::kDeviceLocal));
    return static_cast<BufferId>(buffers_.size() - 1);
  }

  void Release(BufferId id) override {
    Submit();  // recorded work may still use it
    Freed(At(id).size());
    buffers_.at(id).reset();
  }

  void Write(BufferId id, const void* data, size_t bytes) override {
    Buffer& b = At(id);
    if (b.host_visible()) {
      Submit();  // recorded work may still read the old contents
      b.Write(data, bytes);
      return;
    }
    Buffer staging =
        Buffer::Create(*device_, bytes, Buffer::Memory::kHostVisible);
    staging.Write(data, bytes);
    Record();
    commands_->Copy(staging, b, bytes);
    commands_->Barrier();
    staging_.push_back(std::move(staging));
  }

  void Read(BufferId id, void* data, size_t bytes) override {
    const Buffer& b = At(id);
    if (b.host_visible()) {
      Submit();
      b.Read(data, bytes);
      return;
    }
    Buffer readback =
        Buffer::Create(*device_, bytes, Buffer::Memory::kHostVisible);
    Record();
    commands_->Copy(b, readback, bytes);
    commands_->Barrier();
    Submit();
    readback.Read(data, bytes);
  }

  void DiscardPending() override {
    recording_ = false;  // Begin resets the command buffer
    recorded_kernels_.clear();
    for (ComputePipeline& p : pipelines_) p.ResetSets();
    sets_used_ = 0;
    staging_.clear();
  }

  void Run(Kernel kernel, std::initializer_list<BufferId> ids,
           const void* params, size_t param_bytes, size_t items) override {
    ComputePipeline& pipeline = pipelines_[static_cast<int>(kernel)];
    std::vector<const Buffer*> bound;
    for (BufferId id : ids) bound.push_back(&At(id));
    Record();
    if (++sets_used_ >= kSetsPerSubmission) {
      Submit();
      Record();
    }
    const gpu::GroupGrid grid = gpu::GroupsFor(items);
    commands_->Dispatch(pipeline, pipeline.BindBuffers(bound), params,
                        static_cast<uint32_t>(param_bytes), grid.x, grid.y);
    commands_->Barrier();
    if (commands_->Stamp()) recorded_kernels_.push_back(kernel);
  }

 private:
  Buffer& At(BufferId id) {
    std::optional<Buffer>& b = buffers_.at(id);
    if (!b) throw std::logic_error("buffer used after Release");
    return *b;
  }

  void Record() {
    if (recording_) return;
    commands_->Begin();
    recording_ = true;
  }

  // Submits what is recorded and waits; descriptor sets and staging freed.
  void Submit() {
    if (!recording_) return;
    commands_->SubmitAndWait();
    recording_ = false;
    // A stamp after each dispatch: its time is the gap to the one before.
    const std::vector<double>& stamps = commands_->stamp_seconds();
    double previous = 0;
    for (size_t i = 0; i < recorded_kernels_.size() && i < stamps.size(); ++i) {
      kernel_seconds_[static_cast<int>(recorded_kernels_[i])] +=
          stamps[i] - previous;
      previous = stamps[i];
    }
    recorded_kernels_.clear();
    for (ComputePipeline& p : pipelines_) p.ResetSets();
    sets_used_ = 0;
    staging_.clear();
  }

  Instance instance_;
  std::optional<Device> device_;
  std::vector<ComputePipeline> pipelines_;
  std::optional<CommandBuffer> commands_;
  std::vector<std::optional<Buffer>> buffers_;
  std::vector<Buffer> staging_;
  std::vector<Kernel> recorded_kernels_;
  bool recording_ = false;
  uint32_t sets_used_ = 0;
};

}  // namespace

std::unique_ptr<gpu::KernelDevice> CreateKernelDevice(int device_index) {
  return std::make_unique<VulkanKernelDevice>(device_index);
}

}  // namespace obsfm::vulkan
