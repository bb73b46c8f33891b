#pragma once

#include <memory>

#include "obsfm/compute/image_ops.h"

namespace obsfm::vulkan {

// ImageOps on Vulkan device `device_index` (lavapipe on CPU-only machines).
// Throws VulkanError when there is no loader, ICD or such device, or a
// pipeline fails to build.
std::unique_ptr<ImageOps> CreateImageOps(int device_index);

}  // namespace obsfm::vulkan
