#pragma once

#include <vulkan/vulkan.h>

#include <vector>

namespace obsfm::vulkan {

// A headless Vulkan instance (no surface extensions). Validation layers
// when asked and present (OBSFM_VK_VALIDATION=1). Move-only.
class Instance {
 public:
  // Throws VulkanError (e.g. VK_ERROR_INCOMPATIBLE_DRIVER: no ICD).
  static Instance Create(bool validation = false);
  ~Instance();
  Instance(Instance&& other) noexcept;
  Instance& operator=(Instance&& other) noexcept;
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;

  VkInstance handle() const { return instance_; }
  std::vector<VkPhysicalDevice> PhysicalDevices() const;
  bool validation() const { return validation_; }

 private:
  Instance() = default;
  VkInstance instance_ = VK_NULL_HANDLE;
  bool validation_ = false;
};

}  // namespace obsfm::vulkan
