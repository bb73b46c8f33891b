#pragma once

#include <vulkan/vulkan.h>

#include <stdexcept>
#include <string>

namespace obsfm::vulkan {

// A failed Vulkan call: what was attempted and the VkResult's name.
class VulkanError : public std::runtime_error {
 public:
  VulkanError(const std::string& what, VkResult result);
  VkResult result() const { return result_; }

 private:
  VkResult result_;
};

const char* VkResultName(VkResult result);

// Throws VulkanError unless result is VK_SUCCESS.
inline void CheckVk(VkResult result, const char* what) {
  if (result != VK_SUCCESS) throw VulkanError(what, result);
}

}  // namespace obsfm::vulkan
