#pragma once

#include <memory>

#include "host/kernel_device.h"
#include "obsfm/compute/image_ops.h"

namespace obsfm::gpu {

// ImageOps on a KernelDevice (Vulkan or OpenCL) with the SIFT kernels
// themselves (sift_blur, sift_downsample): the blur the GPU SIFT runs.
std::unique_ptr<ImageOps> CreateKernelImageOps(
    std::unique_ptr<KernelDevice> device);

// VLFeat's Gaussian of the width x height plane at src[src_offset] into
// dst[dst_offset]: sift_blur over its columns into tmp (transposed, at 0),
// then over tmp's columns, which are the plane's rows, back into place.
struct GaussianPass {
  KernelDevice::BufferId src, tmp, dst, weights;
  int src_offset = 0, dst_offset = 0;
};
void RunGaussianBlur(KernelDevice& device, const GaussianPass& pass, int width,
                     int height, int radius);

}  // namespace obsfm::gpu
