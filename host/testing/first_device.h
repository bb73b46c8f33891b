#pragma once

#include <memory>

#include "host/kernel_device.h"
#include "obsfm/compute/registry.h"
#ifdef OBSFM_HAVE_OPENCL
#include "host/opencl/opencl_kernel_device.h"
#endif
#ifdef OBSFM_HAVE_VULKAN
#include "host/vulkan/vulkan_kernel_device.h"
#endif

namespace obsfm::gpu {

// For tests: a KernelDevice on the first device `registry` lists for
// `backend`, or nullptr when there is none.
inline std::unique_ptr<KernelDevice> FirstKernelDevice(
    const ComputeRegistry& registry, ComputeBackend backend) {
  const auto devices = registry.Inventory().DevicesOf(backend);
  if (devices.empty()) return nullptr;
#ifdef OBSFM_HAVE_VULKAN
  if (backend == ComputeBackend::kVulkan) {
    return vulkan::CreateKernelDevice(devices.front().index);
  }
#endif
#ifdef OBSFM_HAVE_OPENCL
  if (backend == ComputeBackend::kOpenCl) {
    return opencl::CreateKernelDevice(devices.front().index);
  }
#endif
  return nullptr;
}

}  // namespace obsfm::gpu
