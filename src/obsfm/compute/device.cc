#include "obsfm/compute/device.h"

#include <fmt/format.h>

namespace obsfm {

std::string DescribeDevice(const ComputeDevice& device) {
  return fmt::format("{} {}: {}, {}", BackendName(device.backend), device.index,
                     device.name, device.type);
}

std::vector<ComputeDevice> ComputeInventory::DevicesOf(
    ComputeBackend backend) const {
  std::vector<ComputeDevice> out;
  for (const ComputeDevice& d : devices) {
    if (d.backend == backend) out.push_back(d);
  }
  return out;
}

const ComputeDevice* ComputeInventory::BestGpu(ComputeBackend backend) const {
  const ComputeDevice* best = nullptr;
  for (const ComputeDevice& d : devices) {
    if (d.backend == backend && d.gpu && (!best || d.rank < best->rank)) {
      best = &d;
    }
  }
  return best;
}

const ComputeDevice* ComputeInventory::AutoDevice() const {
  const ComputeDevice* vulkan = BestGpu(ComputeBackend::kVulkan);
  return vulkan ? vulkan : BestGpu(ComputeBackend::kOpenCl);
}

const ComputeDevice* FindDevice(const std::vector<ComputeDevice>& devices,
                                const std::string& request) {
  const ComputeDevice* best = nullptr;
  for (const ComputeDevice& d : devices) {
    if (!request.empty()) {
      if (std::to_string(d.index) == request ||
          d.name.find(request) != std::string::npos) {
        return &d;
      }
    } else if (!best || d.rank < best->rank) {
      best = &d;
    }
  }
  return best;
}

}  // namespace obsfm
