#include "obsfm/compute/backend.h"

#include <stdexcept>

namespace obsfm {

ComputeBackend ParseBackend(const std::string& name) {
  if (name == "auto") return ComputeBackend::kAuto;
  if (name == "vulkan") return ComputeBackend::kVulkan;
  if (name == "opencl") return ComputeBackend::kOpenCl;
  if (name == "cpu") return ComputeBackend::kCpu;
  throw std::invalid_argument("unknown backend \"" + name +
                              "\" (auto, vulkan, opencl, cpu)");
}

std::string BackendName(ComputeBackend backend) {
  switch (backend) {
    case ComputeBackend::kAuto:
      return "auto";
    case ComputeBackend::kVulkan:
      return "vulkan";
    case ComputeBackend::kOpenCl:
      return "opencl";
    case ComputeBackend::kCpu:
      return "cpu";
  }
  return "?";
}

}  // namespace obsfm
