#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "obsfm/feature/backend.h"
#include "obsfm/feature/image_ops.h"

namespace obsfm {

struct ComputeDevice {
  ComputeBackend backend = ComputeBackend::kCpu;
  int index = 0;  // within its backend (for --device)
  std::string name;
  std::string type;  // "discrete GPU", "CPU", ...
  bool gpu = false;  // a real GPU (not a CPU driver)
  uint64_t memory_bytes = 0;
  std::string driver;
};

struct ComputeInventory {
  std::vector<ComputeDevice> devices;  // Vulkan, OpenCL, then the native CPU
  // Why a backend has no device: ("vulkan", "no ICD ..."), ...
  std::vector<std::pair<std::string, std::string>> unavailable;
  // What `--backend auto` picks for image operations, and why.
  ComputeBackend auto_backend = ComputeBackend::kCpu;
  std::string auto_reason;
};

// Every backend built in and every device it finds (never throws).
ComputeInventory ListComputeDevices();

// Image operations on `backend` (`auto`: a Vulkan GPU, else an OpenCL GPU,
// else the native CPU path, the fastest on CPU-only machines in
// tools/bench/bench_blur). Under `auto` a backend that fails to start is
// logged in one line and the next is tried; an explicit backend that fails
// throws std::runtime_error saying why.
std::unique_ptr<ImageOps> CreateImageOps(ComputeBackend backend,
                                         const std::string& device = "");

}  // namespace obsfm
