#pragma once

#include <memory>

#include "host/kernel_device.h"

namespace obsfm::opencl {

// The SIFT kernels (kernels/sift.cl, one program from the program cache) on
// OpenCL device `device_index` (over all platforms): one in-order queue,
// profiling events a kernel.
std::unique_ptr<gpu::KernelDevice> CreateKernelDevice(int device_index);

}  // namespace obsfm::opencl
