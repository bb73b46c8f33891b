#pragma once

#include <string>
#include <vector>

namespace obsfm {

// Where compute work runs. `kAuto` is a request only: a real GPU through
// Vulkan, else a GPU through OpenCL, else the native CPU code (a software
// driver such as lavapipe or PoCL only when asked for by name).
enum class ComputeBackend { kAuto, kVulkan, kOpenCl, kCpu };

// "auto", "vulkan", "opencl", "cpu"; std::invalid_argument otherwise.
ComputeBackend ParseBackend(const std::string& name);
std::string BackendName(ComputeBackend backend);
// "auto", "vulkan", "opencl", "cpu": what --backend takes.
std::vector<std::string> BackendNames();

// What a component asks for: a backend and, optionally, a device of it by
// index or a substring of its name (`--backend`, `--device`).
struct ComputeRequest {
  ComputeBackend backend = ComputeBackend::kAuto;
  std::string device;  // "": the best device of the backend
};

}  // namespace obsfm
