#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>

#include "obsfm/compute/backend.h"

namespace obsfm::gpu {

// The kernels of shaders/include/sift_kernels.h, compact_kernels.h and
// match_kernels.h.
enum class Kernel {
  kSiftIngest,
  kSiftCrop,
  kSiftBlur,
  kSiftDog,
  kSiftExtrema,
  kSiftRefine,
  kSiftGradient,
  kSiftOrientation,
  kSiftDescriptor,
  kSiftFinish,
  kSiftDownsample,
  kCompactCount,
  kCompactScan,
  kCompactWrite,
  kSiftProbe,
  kMatchScan,
};
inline constexpr int kNumKernels = 16;
const char* KernelName(Kernel kernel);  // "sift_blur", as in the sources

// What the GPU SIFT and matcher need of a device: buffers, and 1D dispatches of
// the kernels in submission order (each sees the writes of those before it).
// Vulkan and OpenCL implement it (host/vulkan, host/opencl), so one
// GpuSiftExtractor and one GPU matcher drive both. Errors throw
// std::runtime_error naming the kernel or call and the driver's code.
class KernelDevice {
 public:
  using BufferId = int;
  virtual ~KernelDevice() = default;

  virtual ComputeBackend backend() const = 0;
  virtual std::string name() const = 0;
  // A CPU device (lavapipe, PoCL): few cores, so fewer, larger groups.
  virtual bool is_cpu() const { return false; }
  // The matching kernel multiplies descriptor bytes four at a time with the
  // device's integer dot product instruction.
  virtual bool integer_dot_product() const { return false; }
  // Largest buffer the kernels may bind (lavapipe: 128 MiB).
  virtual uint64_t max_buffer_bytes() const = 0;

  // A device buffer of at least `bytes`, contents undefined, alive as long
  // as the device.
  virtual BufferId Create(size_t bytes) = 0;
  // Frees a buffer once the work submitted so far is done with it.
  virtual void Release(BufferId buffer) = 0;
  // Host data into a buffer before the dispatches that follow.
  virtual void Write(BufferId buffer, const void* data, size_t bytes) = 0;
  // Waits for everything submitted, then copies `bytes` of the buffer out.
  virtual void Read(BufferId buffer, void* data, size_t bytes) = 0;
  // Drops work recorded but not yet submitted (after a failure), so the
  // next image starts clean.
  virtual void DiscardPending() = 0;
  // `items` work-items of `kernel` (groups of OBSFM_GROUP_SIZE) with its
  // buffers in binding order and its parameter struct.
  virtual void Run(Kernel kernel, std::initializer_list<BufferId> buffers,
                   const void* params, size_t param_bytes, size_t items) = 0;

  // Device seconds spent in each kernel since the last ResetProfile (GPU
  // timestamps / profiling events; complete after a Read).
  const std::array<double, kNumKernels>& kernel_seconds() const {
    return kernel_seconds_;
  }
  // Work each kernel did since the last ResetProfile, as its callers count
  // it (CountWork): floating-point operations, and the bytes it has to
  // move at the least (each input and output once); 0 where uncounted.
  const std::array<double, kNumKernels>& kernel_flops() const {
    return kernel_flops_;
  }
  const std::array<double, kNumKernels>& kernel_bytes() const {
    return kernel_bytes_;
  }
  void CountWork(Kernel kernel, double flops, double bytes) {
    kernel_flops_[static_cast<int>(kernel)] += flops;
    kernel_bytes_[static_cast<int>(kernel)] += bytes;
  }
  void ResetProfile() {
    kernel_seconds_.fill(0);
    kernel_flops_.fill(0);
    kernel_bytes_.fill(0);
  }
  // The most bytes of buffers alive at once.
  uint64_t peak_bytes() const { return peak_bytes_; }

 protected:
  void Allocated(uint64_t bytes) {
    live_bytes_ += bytes;
    peak_bytes_ = std::max(peak_bytes_, live_bytes_);
  }
  void Freed(uint64_t bytes) { live_bytes_ -= bytes; }

  std::array<double, kNumKernels> kernel_seconds_{};
  std::array<double, kNumKernels> kernel_flops_{}, kernel_bytes_{};
  uint64_t live_bytes_ = 0, peak_bytes_ = 0;
};

// Groups for `items` work-items: x at most 65535, y the rest.
struct GroupGrid {
  uint32_t x = 1, y = 1;
};
GroupGrid GroupsFor(size_t items);

}  // namespace obsfm::gpu
