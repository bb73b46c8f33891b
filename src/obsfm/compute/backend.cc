#include "obsfm/compute/backend.h"

#include <stdexcept>

#include "obsfm/util/string_util.h"

namespace obsfm {

namespace {

constexpr ComputeBackend kBackends[] = {
    ComputeBackend::kAuto, ComputeBackend::kVulkan, ComputeBackend::kOpenCl,
    ComputeBackend::kCpu};

}  // namespace

ComputeBackend ParseBackend(const std::string& name) {
  for (const ComputeBackend b : kBackends) {
    if (BackendName(b) == name) return b;
  }
  throw std::invalid_argument("unknown backend \"" + name + "\" (" +
                              Join(BackendNames(), ", ") + ")");
}

std::vector<std::string> BackendNames() {
  std::vector<std::string> names;
  for (const ComputeBackend b : kBackends) names.push_back(BackendName(b));
  return names;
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
