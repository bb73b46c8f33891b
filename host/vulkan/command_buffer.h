#pragma once

#include <vulkan/vulkan.h>

#include <cstdint>

#include "host/vulkan/buffer.h"
#include "host/vulkan/compute_pipeline.h"
#include "host/vulkan/device.h"

namespace obsfm::vulkan {

// One primary command buffer with its fence and two timestamp queries (the
// device time between Begin and the submission). Record, SubmitAndWait,
// record again. Move-only.
class CommandBuffer {
 public:
  static CommandBuffer Create(const Device& device);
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
};

}  // namespace obsfm::vulkan
