#pragma once

#include <memory>
#include <string>

#include "obsfm/feature/image_ops.h"

namespace obsfm {

// ImageOps on a Vulkan device (lavapipe on CPU-only machines). Throws
// vk::VulkanError when there is no loader, ICD or device, or a pipeline
// fails to build. `device`: index or name substring ("" = best).
std::unique_ptr<ImageOps> CreateVulkanImageOps(const std::string& device = "");

}  // namespace obsfm
