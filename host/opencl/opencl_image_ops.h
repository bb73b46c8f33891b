#pragma once

#include <memory>

#include "obsfm/compute/image_ops.h"

namespace obsfm::opencl {

// ImageOps on OpenCL device `device_index` (over all platforms; PoCL on
// CPU-only machines). Throws std::runtime_error saying why when there is no
// ICD, no such device, or a program fails to build.
std::unique_ptr<ImageOps> CreateImageOps(int device_index);

}  // namespace obsfm::opencl
