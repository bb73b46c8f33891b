#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "obsfm/compute/backend.h"

namespace obsfm {

// One device of a compute backend, as `obsfm devices` lists it and
// `--device` chooses it.
struct ComputeDevice {
  ComputeBackend backend = ComputeBackend::kCpu;
  int index = 0;  // within its backend: what `--device N` names
  std::string name;
  std::string type;  // "discrete GPU", "CPU", ...
  bool gpu = false;  // a real GPU, not a software driver on the CPU
  // Lower is preferred when no device is named (discrete GPU 0, integrated
  // 1, virtual 2, CPU driver 3, ...).
  int rank = 0;
  uint64_t memory_bytes = 0;
  std::string driver;
};

// "vulkan 0: llvmpipe (LLVM 15.0.6, 256 bits), CPU".
std::string DescribeDevice(const ComputeDevice& device);

// Every device of every registered backend, and why a backend has none.
struct ComputeInventory {
  std::vector<ComputeDevice> devices;  // Vulkan, OpenCL, then the native CPU
  // (backend, why it has no device): "no ICD", "not built", ...
  std::vector<std::pair<ComputeBackend, std::string>> unavailable;

  // The devices of `backend`, in index order.
  std::vector<ComputeDevice> DevicesOf(ComputeBackend backend) const;
  // The real GPU of lowest rank of `backend`; nullptr when it has none.
  const ComputeDevice* BestGpu(ComputeBackend backend) const;
  // What `auto` runs on when every backend has the implementation: the best
  // real GPU of Vulkan, else of OpenCL; nullptr: the native CPU code.
  const ComputeDevice* AutoDevice() const;
};

// The device `request` names among `devices` (its decimal index within its
// backend, or a substring of its name), or with an empty request the one of
// lowest rank; nullptr when none fits.
const ComputeDevice* FindDevice(const std::vector<ComputeDevice>& devices,
                                const std::string& request);

}  // namespace obsfm
