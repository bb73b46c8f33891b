#include "host/register_backends.h"

#include <stdexcept>

#include "obsfm/compute/image_ops.h"

#ifdef OBSFM_HAVE_VULKAN
#include "host/vulkan/device.h"
#include "host/vulkan/instance.h"
#include "host/vulkan/vulkan_image_ops.h"
#endif
#ifdef OBSFM_HAVE_OPENCL
#include "host/opencl/opencl_devices.h"
#include "host/opencl/opencl_image_ops.h"
#endif

namespace obsfm::host {
namespace {

#ifdef OBSFM_HAVE_VULKAN
std::vector<ComputeDevice> ListVulkanDevices() {
  const vulkan::Instance instance = vulkan::Instance::Create(false);
  std::vector<ComputeDevice> out;
  for (const auto& d : vulkan::DescribePhysicalDevices(instance)) {
    ComputeDevice c;
    c.backend = ComputeBackend::kVulkan;
    c.index = d.index;
    c.name = d.name;
    c.type = d.type_name + (d.has_compute_queue ? "" : ", no compute queue");
    c.gpu = d.type == VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU ||
            d.type == VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU ||
            d.type == VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU;
    // A device without a compute queue is listed but never chosen.
    c.rank = d.has_compute_queue ? d.rank : 1000;
    if (!d.has_compute_queue) c.gpu = false;
    c.memory_bytes = d.device_local_bytes;
    c.driver = d.driver;
    out.push_back(c);
  }
  return out;
}

void RegisterVulkan(ComputeRegistry& registry) {
  registry.AddBackend(ComputeBackend::kVulkan, ListVulkanDevices);
  registry.AddFactory<ImageOps, ImageOpsOptions>(
      ComputeBackend::kVulkan, "image operations",
      [](const ComputeDevice& d, const ImageOpsOptions&) {
        return vulkan::CreateImageOps(d.index);
      });
}
#endif

#ifdef OBSFM_HAVE_OPENCL
std::vector<ComputeDevice> ListOpenClDevices() {
  std::string why;
  const auto devices = opencl::ListOpenClDevices(&why);
  if (devices.empty()) throw std::runtime_error(why);
  std::vector<ComputeDevice> out;
  for (const auto& d : devices) {
    ComputeDevice c;
    c.backend = ComputeBackend::kOpenCl;
    c.index = d.index;
    c.name = d.name + " (" + d.platform + ")";
    c.type = d.type_name;
    c.gpu = (d.type & CL_DEVICE_TYPE_GPU) != 0;
    c.rank = d.rank;
    c.memory_bytes = d.global_memory_bytes;
    c.driver = d.driver;
    out.push_back(c);
  }
  return out;
}

void RegisterOpenCl(ComputeRegistry& registry) {
  registry.AddBackend(ComputeBackend::kOpenCl, ListOpenClDevices);
  registry.AddFactory<ImageOps, ImageOpsOptions>(
      ComputeBackend::kOpenCl, "image operations",
      [](const ComputeDevice& d, const ImageOpsOptions&) {
        return opencl::CreateImageOps(d.index);
      });
}
#endif

// A runtime left out of the build is listed with the reason.
void RegisterNotBuilt(ComputeRegistry& registry, ComputeBackend backend,
                      const std::string& option) {
  registry.AddBackend(backend, [option]() -> std::vector<ComputeDevice> {
    throw std::runtime_error("not built (" + option + "=OFF)");
  });
}

}  // namespace

void RegisterComputeBackends(ComputeRegistry& registry) {
#ifdef OBSFM_HAVE_VULKAN
  RegisterVulkan(registry);
#else
  RegisterNotBuilt(registry, ComputeBackend::kVulkan, "OBSFM_VULKAN");
#endif
#ifdef OBSFM_HAVE_OPENCL
  RegisterOpenCl(registry);
#else
  RegisterNotBuilt(registry, ComputeBackend::kOpenCl, "OBSFM_OPENCL");
#endif
}

}  // namespace obsfm::host
