#pragma once

#include <vulkan/vulkan.h>

#include <cstddef>

#include "host/vulkan/device.h"

namespace obsfm::vulkan {

// A storage buffer with its memory. Host-visible buffers (staging, or all
// buffers on a CPU device) can be mapped; device-local ones are filled by
// copies. Move-only.
class Buffer {
 public:
  enum class Memory { kDeviceLocal, kHostVisible };
  static Buffer Create(const Device& device, VkDeviceSize bytes, Memory memory);
  ~Buffer();
  Buffer(Buffer&& other) noexcept;
  Buffer& operator=(Buffer&& other) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  VkBuffer handle() const { return buffer_; }
  VkDeviceSize size() const { return size_; }
  bool host_visible() const { return memory_kind_ == Memory::kHostVisible; }
  // Host-visible only (coherent memory).
  void Write(const void* data, size_t bytes);
  void Read(void* data, size_t bytes) const;

 private:
  Buffer() = default;
  void Destroy();
  VkDevice device_ = VK_NULL_HANDLE;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkDeviceSize size_ = 0;
  Memory memory_kind_ = Memory::kDeviceLocal;
};

}  // namespace obsfm::vulkan
