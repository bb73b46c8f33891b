#include "host/vulkan/device.h"

#include <fmt/format.h>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "host/vulkan/vulkan_error.h"
#include "host/vulkan/vulkan_loader.h"

namespace obsfm::vulkan {
namespace {

const char* TypeName(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return "CPU";
    default:
      return "other";
  }
}

int TypeRank(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return 3;
    default:
      return 4;
  }
}

int ComputeQueueFamily(VkPhysicalDevice device, float* period_ns,
                       bool* timestamps) {
  uint32_t count = 0;
  Vk().vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  Vk().vkGetPhysicalDeviceQueueFamilyProperties(device, &count,
                                                families.data());
  for (uint32_t i = 0; i < count; ++i) {
    if (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) {
      *timestamps = families[i].timestampValidBits > 0;
      return static_cast<int>(i);
    }
  }
  (void)period_ns;
  return -1;
}

bool HasExtension(VkPhysicalDevice device, const char* name) {
  uint32_t count = 0;
  Vk().vkEnumerateDeviceExtensionProperties(device, nullptr, &count, nullptr);
  std::vector<VkExtensionProperties> extensions(count);
  Vk().vkEnumerateDeviceExtensionProperties(device, nullptr, &count,
                                            extensions.data());
  return std::any_of(extensions.begin(), extensions.end(),
                     [&](const VkExtensionProperties& e) {
                       return std::string(e.extensionName) == name;
                     });
}

// The integer dot product's feature and whether the 4 x 8-bit packed
// unsigned form is accelerated, where the device has the extension.
void DescribeIntegerDotProduct(VkPhysicalDevice device,
                               PhysicalDeviceInfo* info) {
  if (!HasExtension(device, VK_KHR_SHADER_INTEGER_DOT_PRODUCT_EXTENSION_NAME)) {
    return;
  }
  VkPhysicalDeviceShaderIntegerDotProductFeaturesKHR features{};
  features.sType =
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SHADER_INTEGER_DOT_PRODUCT_FEATURES_KHR;
  VkPhysicalDeviceFeatures2 features2{};
  features2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2;
  features2.pNext = &features;
  Vk().vkGetPhysicalDeviceFeatures2(device, &features2);
  VkPhysicalDeviceShaderIntegerDotProductPropertiesKHR properties{};
  properties.sType =
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SHADER_INTEGER_DOT_PRODUCT_PROPERTIES_KHR;
  VkPhysicalDeviceProperties2 properties2{};
  properties2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  properties2.pNext = &properties;
  Vk().vkGetPhysicalDeviceProperties2(device, &properties2);
  info->integer_dot_product = features.shaderIntegerDotProduct == VK_TRUE;
  info->integer_dot_accelerated =
      info->integer_dot_product &&
      properties.integerDotProduct4x8BitPackedUnsignedAccelerated == VK_TRUE;
}

}  // namespace

std::vector<PhysicalDeviceInfo> DescribePhysicalDevices(
    const Instance& instance) {
  std::vector<PhysicalDeviceInfo> out;
  const auto devices = instance.PhysicalDevices();
  for (size_t i = 0; i < devices.size(); ++i) {
    PhysicalDeviceInfo info;
    info.index = static_cast<int>(i);
    info.handle = devices[i];
    VkPhysicalDeviceProperties p;
    Vk().vkGetPhysicalDeviceProperties(devices[i], &p);
    info.name = p.deviceName;
    info.type = p.deviceType;
    info.type_name = TypeName(p.deviceType);
    info.rank = TypeRank(p.deviceType);
    info.api_version = p.apiVersion;
    VkPhysicalDeviceDriverProperties driver{};
    driver.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES;
    VkPhysicalDeviceProperties2 p2{};
    p2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
    p2.pNext = &driver;
    Vk().vkGetPhysicalDeviceProperties2(devices[i], &p2);
    info.driver = fmt::format("{} {}", driver.driverName, driver.driverInfo);
    VkPhysicalDeviceMemoryProperties memory;
    Vk().vkGetPhysicalDeviceMemoryProperties(devices[i], &memory);
    for (uint32_t h = 0; h < memory.memoryHeapCount; ++h) {
      if (memory.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) {
        info.device_local_bytes += memory.memoryHeaps[h].size;
      }
    }
    bool timestamps = false;
    float period = 0;
    info.has_compute_queue =
        ComputeQueueFamily(devices[i], &period, &timestamps) >= 0;
    info.timestamp_period_ns = timestamps ? p.limits.timestampPeriod : 0.0f;
    info.max_storage_buffer_range = p.limits.maxStorageBufferRange;
    DescribeIntegerDotProduct(devices[i], &info);
    out.push_back(info);
  }
  return out;
}

Device Device::Create(const PhysicalDeviceInfo& info,
                      bool integer_dot_product) {
  Device d;
  d.info_ = info;
  if (integer_dot_product && !info.integer_dot_product) {
    throw VulkanError(info.name + " has no integer dot product",
                      VK_ERROR_FEATURE_NOT_PRESENT);
  }
  bool timestamps = false;
  float period = 0;
  const int family = ComputeQueueFamily(info.handle, &period, &timestamps);
  if (family < 0) {
    throw VulkanError(info.name + " has no compute queue",
                      VK_ERROR_FEATURE_NOT_PRESENT);
  }
  d.queue_family_ = static_cast<uint32_t>(family);
  const float priority = 1.0f;
  VkDeviceQueueCreateInfo queue{};
  queue.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
  queue.queueFamilyIndex = d.queue_family_;
  queue.queueCount = 1;
  queue.pQueuePriorities = &priority;
  VkDeviceCreateInfo create{};
  create.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
  create.queueCreateInfoCount = 1;
  create.pQueueCreateInfos = &queue;
  VkPhysicalDeviceShaderIntegerDotProductFeaturesKHR dot{};
  const char* dot_extension = VK_KHR_SHADER_INTEGER_DOT_PRODUCT_EXTENSION_NAME;
  if (integer_dot_product) {
    dot.sType =
        VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SHADER_INTEGER_DOT_PRODUCT_FEATURES_KHR;
    dot.shaderIntegerDotProduct = VK_TRUE;
    create.pNext = &dot;
    create.enabledExtensionCount = 1;
    create.ppEnabledExtensionNames = &dot_extension;
  }
  d.integer_dot_product_ = integer_dot_product;
  CheckVk(Vk().vkCreateDevice(info.handle, &create, nullptr, &d.device_),
          "vkCreateDevice");
  Vk().vkGetDeviceQueue(d.device_, d.queue_family_, 0, &d.queue_);
  VkCommandPoolCreateInfo pool{};
  pool.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
  pool.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pool.queueFamilyIndex = d.queue_family_;
  CheckVk(Vk().vkCreateCommandPool(d.device_, &pool, nullptr, &d.pool_),
          "vkCreateCommandPool");
  Vk().vkGetPhysicalDeviceMemoryProperties(info.handle, &d.memory_);
  return d;
}

void Device::Destroy() {
  if (device_ == VK_NULL_HANDLE) return;
  Vk().vkDeviceWaitIdle(device_);
  if (pool_ != VK_NULL_HANDLE)
    Vk().vkDestroyCommandPool(device_, pool_, nullptr);
  Vk().vkDestroyDevice(device_, nullptr);
  device_ = VK_NULL_HANDLE;
  pool_ = VK_NULL_HANDLE;
}

Device::~Device() { Destroy(); }

Device::Device(Device&& other) noexcept
    : info_(other.info_),
      device_(std::exchange(other.device_, VK_NULL_HANDLE)),
      queue_(other.queue_),
      pool_(std::exchange(other.pool_, VK_NULL_HANDLE)),
      queue_family_(other.queue_family_),
      memory_(other.memory_),
      integer_dot_product_(other.integer_dot_product_) {}

Device& Device::operator=(Device&& other) noexcept {
  if (this != &other) {
    Destroy();
    info_ = other.info_;
    device_ = std::exchange(other.device_, VK_NULL_HANDLE);
    queue_ = other.queue_;
    pool_ = std::exchange(other.pool_, VK_NULL_HANDLE);
    queue_family_ = other.queue_family_;
    memory_ = other.memory_;
    integer_dot_product_ = other.integer_dot_product_;
  }
  return *this;
}

uint32_t Device::FindMemoryType(uint32_t type_bits,
                                VkMemoryPropertyFlags flags) const {
  for (uint32_t i = 0; i < memory_.memoryTypeCount; ++i) {
    if ((type_bits & (1u << i)) &&
        (memory_.memoryTypes[i].propertyFlags & flags) == flags) {
      return i;
    }
  }
  throw VulkanError(info_.name + ": no memory type with the needed flags",
                    VK_ERROR_FEATURE_NOT_PRESENT);
}

}  // namespace obsfm::vulkan
