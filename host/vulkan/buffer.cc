#include "host/vulkan/buffer.h"

#include <cstring>
#include <stdexcept>
#include <utility>

#include "host/vulkan/vulkan_error.h"
#include "host/vulkan/vulkan_loader.h"

namespace obsfm::vulkan {

Buffer Buffer::Create(const Device& device, VkDeviceSize bytes, Memory memory) {
  Buffer b;
  b.device_ = device.handle();
  b.size_ = std::max<VkDeviceSize>(bytes, 4);
  b.memory_kind_ = memory;
  VkBufferCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  info.size = b.size_;
  info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT |
               VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
               VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  CheckVk(Vk().vkCreateBuffer(b.device_, &info, nullptr, &b.buffer_),
          "vkCreateBuffer");
  VkMemoryRequirements req;
  Vk().vkGetBufferMemoryRequirements(b.device_, b.buffer_, &req);
  VkMemoryAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  alloc.allocationSize = req.size;
  alloc.memoryTypeIndex = device.FindMemoryType(
      req.memoryTypeBits, memory == Memory::kHostVisible
                              ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT |
                                    VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
                              : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  CheckVk(Vk().vkAllocateMemory(b.device_, &alloc, nullptr, &b.memory_),
          "vkAllocateMemory");
  CheckVk(Vk().vkBindBufferMemory(b.device_, b.buffer_, b.memory_, 0),
          "vkBindBufferMemory");
  return b;
}

void Buffer::Destroy() {
  if (device_ == VK_NULL_HANDLE) return;
  if (buffer_ != VK_NULL_HANDLE)
    Vk().vkDestroyBuffer(device_, buffer_, nullptr);
  if (memory_ != VK_NULL_HANDLE) Vk().vkFreeMemory(device_, memory_, nullptr);
  buffer_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
}

Buffer::~Buffer() { Destroy(); }

Buffer::Buffer(Buffer&& other) noexcept
    : device_(other.device_),
      buffer_(std::exchange(other.buffer_, VK_NULL_HANDLE)),
      memory_(std::exchange(other.memory_, VK_NULL_HANDLE)),
      size_(other.size_),
      memory_kind_(other.memory_kind_) {}

Buffer& Buffer::operator=(Buffer&& other) noexcept {
  if (this != &other) {
    Destroy();
    device_ = other.device_;
    buffer_ = std::exchange(other.buffer_, VK_NULL_HANDLE);
    memory_ = std::exchange(other.memory_, VK_NULL_HANDLE);
    size_ = other.size_;
    memory_kind_ = other.memory_kind_;
  }
  return *this;
}

void Buffer::Write(const void* data, size_t bytes) {
  if (!host_visible() || bytes > size_) {
    throw std::logic_error("Buffer::Write: not host visible or too large");
  }
  void* mapped = nullptr;
  CheckVk(Vk().vkMapMemory(device_, memory_, 0, bytes, 0, &mapped),
          "vkMapMemory");
  std::memcpy(mapped, data, bytes);
  Vk().vkUnmapMemory(device_, memory_);
}

void Buffer::Read(void* data, size_t bytes) const {
  if (!host_visible() || bytes > size_) {
    throw std::logic_error("Buffer::Read: not host visible or too large");
  }
  void* mapped = nullptr;
  CheckVk(Vk().vkMapMemory(device_, memory_, 0, bytes, 0, &mapped),
          "vkMapMemory");
  std::memcpy(data, mapped, bytes);
  Vk().vkUnmapMemory(device_, memory_);
}

}  // namespace obsfm::vulkan
