#include "host/vulkan/instance.h"

#include <cstring>
#include <utility>

#include "host/vulkan/vulkan_error.h"
#include "host/vulkan/vulkan_loader.h"

namespace obsfm::vulkan {

Instance Instance::Create(bool validation) {
  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = "obsfm";
  app.apiVersion = VK_API_VERSION_1_1;
  const char* layer = "VK_LAYER_KHRONOS_validation";
  bool have_layer = false;
  if (validation) {
    uint32_t count = 0;
    Vk().vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> layers(count);
    Vk().vkEnumerateInstanceLayerProperties(&count, layers.data());
    for (const auto& l : layers)
      have_layer |= std::strcmp(l.layerName, layer) == 0;
  }
  VkInstanceCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  info.pApplicationInfo = &app;
  if (have_layer) {
    info.enabledLayerCount = 1;
    info.ppEnabledLayerNames = &layer;
  }
  Instance instance;
  CheckVk(Vk().vkCreateInstance(&info, nullptr, &instance.instance_),
          "vkCreateInstance");
  instance.validation_ = have_layer;
  return instance;
}

Instance::~Instance() {
  if (instance_ != VK_NULL_HANDLE) Vk().vkDestroyInstance(instance_, nullptr);
}

Instance::Instance(Instance&& other) noexcept
    : instance_(std::exchange(other.instance_, VK_NULL_HANDLE)),
      validation_(other.validation_) {}

Instance& Instance::operator=(Instance&& other) noexcept {
  if (this != &other) {
    if (instance_ != VK_NULL_HANDLE) Vk().vkDestroyInstance(instance_, nullptr);
    instance_ = std::exchange(other.instance_, VK_NULL_HANDLE);
    validation_ = other.validation_;
  }
  return *this;
}

std::vector<VkPhysicalDevice> Instance::PhysicalDevices() const {
  uint32_t count = 0;
  CheckVk(Vk().vkEnumeratePhysicalDevices(instance_, &count, nullptr),
          "vkEnumeratePhysicalDevices");
  std::vector<VkPhysicalDevice> devices(count);
  CheckVk(Vk().vkEnumeratePhysicalDevices(instance_, &count, devices.data()),
          "vkEnumeratePhysicalDevices");
  return devices;
}

}  // namespace obsfm::vulkan
