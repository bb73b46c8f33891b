#pragma once

#include <memory>

#include "host/kernel_device.h"

namespace obsfm::vulkan {

// The SIFT kernels (shaders/sift.comp, one SPIR-V module each) on Vulkan
// device `device_index`: commands recorded into one command buffer and
// submitted at each Read; storage buffers device-local on a GPU (staging
// copies), host-visible on a CPU device (lavapipe).
std::unique_ptr<gpu::KernelDevice> CreateKernelDevice(int device_index);

}  // namespace obsfm::vulkan
