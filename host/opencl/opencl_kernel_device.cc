#include "host/opencl/opencl_kernel_device.h"

#include <fmt/format.h>

#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "host/opencl/opencl_devices.h"
#include "host/opencl/program_cache.h"
#include "match_cl.h"
#include "obsfm_kernel.h"  // OBSFM_GROUP_SIZE
#include "sift_cl.h"

namespace obsfm::opencl {
namespace {

using gpu::Kernel;

std::runtime_error ClFailure(const std::string& what, const cl::Error& e) {
  return std::runtime_error(
      fmt::format("OpenCL {}: {} failed ({})", what, e.what(), e.err()));
}

class OpenClKernelDevice : public gpu::KernelDevice {
 public:
  explicit OpenClKernelDevice(int index) {
    std::string why;
    const auto devices = ListOpenClDevices(&why);
    if (devices.empty()) throw std::runtime_error("OpenCL: " + why);
    if (index < 0 || index >= static_cast<int>(devices.size())) {
      throw std::runtime_error("OpenCL: no device " + std::to_string(index));
    }
    info_ = devices[index];
    try {
      context_ = cl::Context(info_.device);
      queue_ =
          cl::CommandQueue(context_, info_.device, CL_QUEUE_PROFILING_ENABLE);
      cache_.emplace(context_, info_.device);
      max_alloc_ = info_.device.getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
    } catch (const cl::Error& e) {
      throw ClFailure("device setup", e);
    }
    const cl::Program sift = BuildProgram("kernels/sift.cl", kSiftCl);
    const cl::Program match = BuildProgram("kernels/match.cl", kMatchCl);
    try {
      for (int k = 0; k < gpu::kNumKernels; ++k) {
        const auto kernel = static_cast<Kernel>(k);
        kernels_.emplace_back(kernel >= Kernel::kMatchScan ? match : sift,
                              gpu::KernelName(kernel));
      }
    } catch (const cl::Error& e) {
      throw ClFailure("kernels", e);
    }
  }

  ComputeBackend backend() const override { return ComputeBackend::kOpenCl; }
  std::string name() const override {
    return info_.name + " (OpenCL, " + info_.platform + ")";
  }
  bool is_cpu() const override {
    return (info_.type & CL_DEVICE_TYPE_CPU) != 0;
  }
  uint64_t max_buffer_bytes() const override { return max_alloc_; }

  BufferId Create(size_t bytes) override {
    Allocated(bytes);
    try {
      buffers_.emplace_back(context_, CL_MEM_READ_WRITE, bytes);
      sizes_.push_back(bytes);
    } catch (const cl::Error& e) {
      throw ClFailure(fmt::format("buffer of {} bytes", bytes), e);
    }
    return static_cast<BufferId>(buffers_.size() - 1);
  }

  // The queue is in order and OpenCL keeps a released buffer until the
  // commands using it are done.
  void Release(BufferId id) override {
    Freed(sizes_.at(id));
    sizes_.at(id) = 0;
    buffers_.at(id) = cl::Buffer();
  }

  void Write(BufferId id, const void* data, size_t bytes) override {
    try {
      queue_.enqueueWriteBuffer(buffers_.at(id), CL_TRUE, 0, bytes, data);
    } catch (const cl::Error& e) {
      throw ClFailure("write", e);
    }
  }

  void Read(BufferId id, void* data, size_t bytes) override {
    try {
      queue_.enqueueReadBuffer(buffers_.at(id), CL_TRUE, 0, bytes, data);
      for (auto& [kernel, event] : events_) {
        kernel_seconds_[static_cast<int>(kernel)] +=
            (event.getProfilingInfo<CL_PROFILING_COMMAND_END>() -
             event.getProfilingInfo<CL_PROFILING_COMMAND_START>()) *
            1e-9;
      }
      events_.clear();
    } catch (const cl::Error& e) {
      throw ClFailure("read", e);
    }
  }

  // Enqueued work cannot be withdrawn: wait it out, keep no events.
  void DiscardPending() override {
    try {
      queue_.finish();
    } catch (const cl::Error&) {
    }
    events_.clear();
  }

  void Run(Kernel kernel, std::initializer_list<BufferId> ids,
           const void* params, size_t param_bytes, size_t items) override {
    cl::Kernel& k = kernels_[static_cast<int>(kernel)];
    try {
      cl_uint arg = 0;
      for (BufferId id : ids) k.setArg(arg++, buffers_.at(id));
      k.setArg(arg, param_bytes, params);
      const gpu::GroupGrid grid = gpu::GroupsFor(items);
      cl::Event event;
      queue_.enqueueNDRangeKernel(
          k, cl::NullRange,
          cl::NDRange(static_cast<size_t>(grid.x) * OBSFM_GROUP_SIZE, grid.y),
          cl::NDRange(OBSFM_GROUP_SIZE, 1), nullptr, &event);
      events_.emplace_back(kernel, std::move(event));
    } catch (const cl::Error& e) {
      throw ClFailure(gpu::KernelName(kernel), e);
    }
  }

 private:
  cl::Program BuildProgram(const std::string& file, const char* source) {
    try {
      return cache_->Get(source, BuildOptions());
    } catch (const std::exception& e) {
      throw std::runtime_error(file + ": " + e.what());
    }
  }

  // Correctly rounded division and sqrt where the device offers them (as
  // the CPU path and VLFeat compute).
  std::string BuildOptions() const {
    const cl_device_fp_config fp =
        info_.device.getInfo<CL_DEVICE_SINGLE_FP_CONFIG>();
    return (fp & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT)
               ? "-cl-fp32-correctly-rounded-divide-sqrt"
               : "";
  }

  OpenClDeviceInfo info_;
  cl::Context context_;
  cl::CommandQueue queue_;
  std::optional<ProgramCache> cache_;
  uint64_t max_alloc_ = 0;
  std::vector<cl::Kernel> kernels_;
  std::vector<cl::Buffer> buffers_;
  std::vector<size_t> sizes_;  // of buffers_, 0 once released
  std::vector<std::pair<Kernel, cl::Event>> events_;
};

}  // namespace

std::unique_ptr<gpu::KernelDevice> CreateKernelDevice(int device_index) {
  return std::make_unique<OpenClKernelDevice>(device_index);
}

}  // namespace obsfm::opencl
