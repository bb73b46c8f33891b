#pragma once

#include <memory>
#include <string>

#include "obsfm/feature/image_ops.h"

namespace obsfm {

// ImageOps on an OpenCL device (PoCL on CPU-only machines). Throws
// std::runtime_error saying why when there is no ICD, no device, or a
// program fails to build. `device`: index or name substring ("" = best).
std::unique_ptr<ImageOps> CreateOpenClImageOps(const std::string& device = "");

}  // namespace obsfm
