#pragma once

#include <memory>

#include "host/kernel_device.h"
#include "obsfm/matching/matcher.h"

namespace obsfm::gpu {

// Descriptor matching on a KernelDevice (Vulkan or OpenCL): the two best
// neighbours of every descriptor in both directions by exact dot products
// on the device (shaders/include/match_kernels.h), then the CPU matcher's
// rule (MatchesFromNeighbours): the CPU brute force's matches, pair by
// pair, guided ones included. Unlike the CPU path it never switches to
// approximate (FLANN) neighbours for large sets. A batch is one
// submission; each image's descriptors are uploaded once and stay on the
// device while recently used. A batch whose device work fails is matched
// by the CPU brute force, with one warning.
std::unique_ptr<FeatureMatcher> CreateGpuFeatureMatcher(
    std::unique_ptr<KernelDevice> device, const MatchingOptions& options);

// The device of a matcher from CreateGpuFeatureMatcher (its kernel profile
// and buffer bytes), or nullptr for any other matcher.
KernelDevice* GpuMatcherDevice(const FeatureMatcher& matcher);

}  // namespace obsfm::gpu
