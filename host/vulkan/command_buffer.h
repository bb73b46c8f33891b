#pragma once

#include <vulkan/vulkan.h>

#include <cstdint>
#include <vector>

#include "host/vulkan/buffer.h"
#include "host/vulkan/compute_pipeline.h"
#include "host/vulkan/device.h"

namespace obsfm::vulkan {

// One primary command buffer with its fence and timestamp queries: the
// device time between Begin and the submission, and optional stamps in
// between (Stamp) for a per-dispatch profile. Record, SubmitAndWait,
// record again. Move-only.
class CommandBuffer {
 public:
  // Room for `max_stamps` Stamp() calls a submission.
  static CommandBuffer Create(const Device& device, uint32_t max_stamps = 0);
  ~CommandBuffer();
  CommandBuffer(CommandBuffer&& other) noexcept;
  CommandBuffer& operator=(CommandBuffer&& other) noexcept;
  CommandBuffer(const CommandBuffer&) = delete;
  CommandBuffer& operator=(const CommandBuffer&) = delete;

  void Begin();
  void Copy(const Buffer& src, const Buffer& dst, VkDeviceSize bytes);
  void Dispatch(const ComputePipeline& pipeline, VkDescriptorSet set,
                const void* push_constants, uint32_t push_bytes,
                uint32_t groups_x, uint32_t groups_y);
  // Makes earlier shader and transfer writes visible to later reads.
  void Barrier();
  // A timestamp once the work recorded so far is done; false when there is
  // no room or no timestamp support.
  bool Stamp();
  // After SubmitAndWait: seconds from Begin to each Stamp, in order.
  const std::vector<double>& stamp_seconds() const { return stamp_seconds_; }
  // Ends, submits, waits for the fence. Returns the device seconds between
  // Begin and the end (0 without timestamp support).
  double SubmitAndWait();

 private:
  CommandBuffer() = default;
  void Destroy();
  const Device* device_ = nullptr;
  VkCommandBuffer buffer_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  uint32_t capacity_ = 2;  // queries in the pool: begin, stamps, end
  uint32_t used_ = 0;      // queries written since Begin
  std::vector<double> stamp_seconds_;
};

}  // namespace obsfm::vulkan
