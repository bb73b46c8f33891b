#pragma once

#include <string>

namespace obsfm {

enum class ComputeBackend { kAuto, kVulkan, kOpenCl, kCpu };

// "auto", "vulkan", "opencl", "cpu"; std::invalid_argument otherwise.
ComputeBackend ParseBackend(const std::string& name);
std::string BackendName(ComputeBackend backend);

// The backend that serves a request for `what` ("SIFT", "matching"): `auto`
// takes the best available (the CPU until the GPU backends exist); an
// explicit backend that is not available throws std::runtime_error saying so,
// never a silent switch.
ComputeBackend ResolveBackend(ComputeBackend requested,
                              const std::string& what);

}  // namespace obsfm
