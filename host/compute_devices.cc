#include "compute_devices.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <stdexcept>

#ifdef OBSFM_HAVE_VULKAN
#include "vulkan/device.h"
#include "vulkan/instance.h"
#include "vulkan/vulkan_error.h"
#include "vulkan/vulkan_image_ops.h"
#endif
#ifdef OBSFM_HAVE_OPENCL
#include "opencl/opencl_devices.h"
#include "opencl/opencl_image_ops.h"
#endif

namespace obsfm {

ComputeInventory ListComputeDevices() {
  ComputeInventory inv;
#ifdef OBSFM_HAVE_VULKAN
  try {
    const vk::Instance instance = vk::Instance::Create(false);
    const auto devices = vk::DescribePhysicalDevices(instance);
    if (devices.empty()) inv.unavailable.push_back({"vulkan", "no device"});
    for (const auto& d : devices) {
      ComputeDevice c;
      c.backend = ComputeBackend::kVulkan;
      c.index = d.index;
      c.name = d.name;
      c.type = d.type_name + (d.has_compute_queue ? "" : ", no compute queue");
      c.gpu = d.type == VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU ||
              d.type == VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU ||
              d.type == VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU;
      c.memory_bytes = d.device_local_bytes;
      c.driver = d.driver;
      inv.devices.push_back(c);
    }
  } catch (const std::exception& e) {
    inv.unavailable.push_back({"vulkan", e.what()});
  }
#else
  inv.unavailable.push_back({"vulkan", "not built (OBSFM_VULKAN=OFF)"});
#endif
#ifdef OBSFM_HAVE_OPENCL
  std::string why;
  const auto cl_devices = cl_host::ListOpenClDevices(&why);
  if (cl_devices.empty()) inv.unavailable.push_back({"opencl", why});
  for (const auto& d : cl_devices) {
    ComputeDevice c;
    c.backend = ComputeBackend::kOpenCl;
    c.index = d.index;
    c.name = d.name + " (" + d.platform + ")";
    c.type = d.type_name;
    c.gpu = (d.type & CL_DEVICE_TYPE_GPU) != 0;
    c.memory_bytes = d.global_memory_bytes;
    c.driver = d.driver;
    inv.devices.push_back(c);
  }
#else
  inv.unavailable.push_back({"opencl", "not built (OBSFM_OPENCL=OFF)"});
#endif
  ComputeDevice cpu;
  cpu.backend = ComputeBackend::kCpu;
  cpu.name = "native CPU code";
  cpu.type = "CPU";
  cpu.driver = "built in";
  inv.devices.push_back(cpu);
  inv.auto_backend = ComputeBackend::kCpu;
  inv.auto_reason =
      "no GPU: the native CPU path is faster than lavapipe and PoCL here "
      "(tools/bench/bench_blur)";
  for (const ComputeBackend b :
       {ComputeBackend::kVulkan, ComputeBackend::kOpenCl}) {
    for (const ComputeDevice& d : inv.devices) {
      if (d.backend == b && d.gpu) {
        inv.auto_backend = b;
        inv.auto_reason = "GPU " + d.name;
        return inv;
      }
    }
  }
  return inv;
}

namespace {

std::unique_ptr<ImageOps> CreateOn(ComputeBackend backend,
                                   const std::string& device) {
  switch (backend) {
    case ComputeBackend::kVulkan:
#ifdef OBSFM_HAVE_VULKAN
      return CreateVulkanImageOps(device);
#else
      throw std::runtime_error("Vulkan: not built (OBSFM_VULKAN=OFF)");
#endif
    case ComputeBackend::kOpenCl:
#ifdef OBSFM_HAVE_OPENCL
      return CreateOpenClImageOps(device);
#else
      throw std::runtime_error("OpenCL: not built (OBSFM_OPENCL=OFF)");
#endif
    default:
      return CreateCpuImageOps();
  }
}

}  // namespace

std::unique_ptr<ImageOps> CreateImageOps(ComputeBackend backend,
                                         const std::string& device) {
  if (backend != ComputeBackend::kAuto) {
    try {
      return CreateOn(backend, device);
    } catch (const std::exception& e) {
      throw std::runtime_error(
          fmt::format("backend {}: {}", BackendName(backend), e.what()));
    }
  }
  const ComputeInventory inv = ListComputeDevices();
  if (inv.auto_backend != ComputeBackend::kCpu) {
    try {
      return CreateOn(inv.auto_backend, device);
    } catch (const std::exception& e) {
      spdlog::warn("backend auto: {} failed ({}); using the CPU",
                   BackendName(inv.auto_backend), e.what());
    }
  }
  return CreateCpuImageOps();
}

}  // namespace obsfm
