#pragma once

#include <memory>

#include "host/kernel_device.h"
#include "obsfm/compute/image_ops.h"

namespace obsfm::gpu {

// ImageOps on a KernelDevice (Vulkan or OpenCL) with the SIFT kernels
// themselves (sift_blur, sift_downsample): the blur the GPU SIFT runs.
std::unique_ptr<ImageOps> CreateKernelImageOps(
    std::unique_ptr<KernelDevice> device);

}  // namespace obsfm::gpu
