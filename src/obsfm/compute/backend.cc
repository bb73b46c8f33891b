#include "obsfm/compute/backend.h"

#include <fmt/format.h>

#include <algorithm>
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

namespace {

// The entries of a comma list, trimmed.
std::vector<std::string> DeviceList(const std::string& devices) {
  std::vector<std::string> list;
  for (size_t begin = 0;;) {
    const size_t comma = devices.find(',', begin);
    list.emplace_back(
        Trim(std::string_view(devices).substr(begin, comma - begin)));
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return list;
}

}  // namespace

std::string DeviceOfLocalRank(const std::string& devices, int local_rank) {
  if (devices.find(',') == std::string::npos) return devices;
  const std::vector<std::string> list = DeviceList(devices);
  return list[static_cast<size_t>(std::max(0, local_rank)) % list.size()];
}

std::string DeviceListProblem(const std::string& devices) {
  if (devices.find(',') == std::string::npos) return "";
  const std::vector<std::string> list = DeviceList(devices);
  for (size_t i = 0; i < list.size(); ++i) {
    if (list[i].empty()) {
      return fmt::format(
          "entry {} of '{}' is empty: give a device (index or name) for "
          "each, e.g. 0,1",
          i + 1, EchoText(devices, 40));
    }
  }
  return "";
}

}  // namespace obsfm
