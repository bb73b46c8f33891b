#pragma once

#include <vulkan/vulkan.h>

#include <cstdint>
#include <string>
#include <vector>

#include "host/vulkan/instance.h"

namespace obsfm::vulkan {

// What obsfm devices and the choice of a device need to know.
struct PhysicalDeviceInfo {
  int index = 0;
  VkPhysicalDevice handle = VK_NULL_HANDLE;
  std::string name;
  VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
  std::string type_name;  // "discrete GPU", "CPU", ...
  uint64_t device_local_bytes = 0;
  std::string driver;  // name and version
  uint32_t api_version = 0;
  bool has_compute_queue = false;
  float timestamp_period_ns = 0;  // 0: no timestamps on the compute queue
  uint64_t max_storage_buffer_range = 0;  // bytes one binding may span
  int rank = 0;  // preference: discrete 0 > integrated > virtual > CPU
  // VK_KHR_shader_integer_dot_product with shaderIntegerDotProduct, and
  // whether the device says its 4 x 8-bit packed unsigned dot product runs
  // in hardware (not emulated).
  bool integer_dot_product = false;
  bool integer_dot_accelerated = false;
};

std::vector<PhysicalDeviceInfo> DescribePhysicalDevices(
    const Instance& instance);

// A logical device with one compute queue and a command pool. Move-only.
class Device {
 public:
  // With `integer_dot_product`, VK_KHR_shader_integer_dot_product and its
  // feature enabled (the device must have them).
  static Device Create(const PhysicalDeviceInfo& info,
                       bool integer_dot_product = false);
  ~Device();
  Device(Device&& other) noexcept;
  Device& operator=(Device&& other) noexcept;
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  VkDevice handle() const { return device_; }
  VkQueue queue() const { return queue_; }
  VkCommandPool command_pool() const { return pool_; }
  const PhysicalDeviceInfo& info() const { return info_; }
  // A memory type with all `flags` among `type_bits`; throws if none.
  uint32_t FindMemoryType(uint32_t type_bits,
                          VkMemoryPropertyFlags flags) const;
  // A CPU device shares the host's memory: no staging copies.
  bool is_cpu() const { return info_.type == VK_PHYSICAL_DEVICE_TYPE_CPU; }
  // Shaders may use OpUDot (enabled at creation).
  bool integer_dot_product() const { return integer_dot_product_; }

 private:
  Device() = default;
  void Destroy();
  PhysicalDeviceInfo info_;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  uint32_t queue_family_ = 0;
  VkPhysicalDeviceMemoryProperties memory_{};
  bool integer_dot_product_ = false;
};

}  // namespace obsfm::vulkan
