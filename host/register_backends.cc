#include "host/register_backends.h"

#include <stdexcept>

#include "host/gpu_match/gpu_feature_matcher.h"
#include "host/gpu_sift/gpu_sift_extractor.h"
#include "host/gpu_sift/kernel_image_ops.h"
#include "obsfm/compute/image_ops.h"
#include "obsfm/feature/sift.h"
#include "obsfm/matching/matcher.h"

#ifdef OBSFM_HAVE_VULKAN
#include "host/vulkan/device.h"
#include "host/vulkan/instance.h"
#include "host/vulkan/vulkan_kernel_device.h"
#endif
#ifdef OBSFM_HAVE_OPENCL
#include "host/opencl/opencl_devices.h"
#include "host/opencl/opencl_kernel_device.h"
#endif

namespace obsfm::host {
namespace {

#if defined(OBSFM_HAVE_VULKAN) || defined(OBSFM_HAVE_OPENCL)
using KernelDeviceFactory =
    std::unique_ptr<gpu::KernelDevice> (*)(int device_index);

// A runtime's devices and, over its KernelDevice, the GPU image operations,
// SIFT and matching: the same for every runtime.
void RegisterKernelBackend(ComputeRegistry& registry, ComputeBackend backend,
                           std::vector<ComputeDevice> (*list_devices)(),
                           KernelDeviceFactory device) {
  registry.AddBackend(backend, list_devices);
  registry.AddFactory<ImageOps, ImageOpsOptions>(
      backend, "image operations",
      [device](const ComputeDevice& d, const ImageOpsOptions&) {
        return gpu::CreateKernelImageOps(device(d.index));
      });
  registry.AddFactory<FeatureExtractor, SiftExtractionOptions>(
      backend, "SIFT",
      [device](const ComputeDevice& d, const SiftExtractionOptions& options) {
        return gpu::CreateGpuSiftExtractor(device(d.index), options);
      });
  registry.AddFactory<FeatureMatcher, MatchingOptions>(
      backend, "matching",
      [device](const ComputeDevice& d, const MatchingOptions& options) {
        return gpu::CreateGpuFeatureMatcher(device(d.index), options);
      });
}
#endif

#ifdef OBSFM_HAVE_VULKAN
std::vector<ComputeDevice> ListVulkanDevices() {
  const vulkan::Instance instance = vulkan::Instance::Create(false);
  std::vector<ComputeDevice> out;
  for (const auto& d : vulkan::DescribePhysicalDevices(instance)) {
    const bool gpu_type = d.type == VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU ||
                          d.type == VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU ||
                          d.type == VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU;
    // A device without a compute queue is listed but never chosen.
    const bool usable = d.has_compute_queue;
    const std::string dot = d.integer_dot_accelerated ? "; integer dot product"
                            : d.integer_dot_product
                                ? "; integer dot product (emulated)"
                                : "";
    out.push_back({.backend = ComputeBackend::kVulkan,
                   .index = d.index,
                   .name = d.name,
                   .type = d.type_name + (usable ? "" : ", no compute queue"),
                   .gpu = gpu_type && usable,
                   .rank = usable ? d.rank : 1000,
                   .memory_bytes = d.device_local_bytes,
                   .driver = d.driver + dot});
  }
  return out;
}

#endif

#ifdef OBSFM_HAVE_OPENCL
std::vector<ComputeDevice> ListOpenClDevices() {
  std::string why;
  const auto devices = opencl::ListOpenClDevices(&why);
  if (devices.empty()) throw std::runtime_error(why);
  std::vector<ComputeDevice> out;
  for (const auto& d : devices) {
    out.push_back({.backend = ComputeBackend::kOpenCl,
                   .index = d.index,
                   .name = d.name + " (" + d.platform + ")",
                   .type = d.type_name,
                   .gpu = (d.type & CL_DEVICE_TYPE_GPU) != 0,
                   .rank = d.rank,
                   .memory_bytes = d.global_memory_bytes,
                   .driver = d.driver});
  }
  return out;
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
  RegisterKernelBackend(registry, ComputeBackend::kVulkan, ListVulkanDevices,
                        vulkan::CreateKernelDevice);
#else
  RegisterNotBuilt(registry, ComputeBackend::kVulkan, "OBSFM_VULKAN");
#endif
#ifdef OBSFM_HAVE_OPENCL
  RegisterKernelBackend(registry, ComputeBackend::kOpenCl, ListOpenClDevices,
                        opencl::CreateKernelDevice);
#else
  RegisterNotBuilt(registry, ComputeBackend::kOpenCl, "OBSFM_OPENCL");
#endif
}

const ComputeRegistry& BuiltRegistry() {
  static const ComputeRegistry* registry = [] {
    auto* r = new ComputeRegistry;
    RegisterComputeBackends(*r);
    return r;
  }();
  return *registry;
}

}  // namespace obsfm::host
