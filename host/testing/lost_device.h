#pragma once

#include <stdexcept>
#include <string>

#include "host/kernel_device.h"

namespace obsfm::gpu {

// For tests: a KernelDevice whose every submission fails, as a lost device
// would (the first Read throws).
class LostDevice : public KernelDevice {
 public:
  ComputeBackend backend() const override { return ComputeBackend::kVulkan; }
  std::string name() const override { return "lost device"; }
  uint64_t max_buffer_bytes() const override { return 1ull << 30; }
  BufferId Create(size_t) override { return next_++; }
  void Release(BufferId) override {}
  void DiscardPending() override {}
  void Write(BufferId, const void*, size_t) override {}
  void Read(BufferId, void*, size_t) override {
    throw std::runtime_error("vkQueueSubmit: VK_ERROR_DEVICE_LOST");
  }
  void Run(Kernel, std::initializer_list<BufferId>, const void*, size_t,
           size_t) override {}

 private:
  BufferId next_ = 0;
};

}  // namespace obsfm::gpu
