#include "host/opencl/opencl_devices.h"

#include <fmt/format.h>

#include <algorithm>

#include "host/opencl/opencl_loader.h"

namespace obsfm::opencl {
namespace {

int Rank(cl_device_type type) {
  if (type & CL_DEVICE_TYPE_GPU) return 0;
  if (type & CL_DEVICE_TYPE_ACCELERATOR) return 1;
  if (type & CL_DEVICE_TYPE_CPU) return 2;
  return 3;
}

}  // namespace

std::vector<OpenClDeviceInfo> ListOpenClDevices(std::string* why) {
  std::vector<OpenClDeviceInfo> out;
  std::vector<cl::Platform> platforms;
  if (const std::string error = OpenClLoaderError(); !error.empty()) {
    if (why) *why = error;
    return out;
  }
  try {
    cl::Platform::get(&platforms);
  } catch (const cl::Error& e) {
    if (why)
      *why = fmt::format("no OpenCL platform ({} {})", e.what(), e.err());
    return out;
  }
  for (const cl::Platform& platform : platforms) {
    std::vector<cl::Device> devices;
    try {
      platform.getDevices(CL_DEVICE_TYPE_ALL, &devices);
    } catch (const cl::Error&) {
      continue;  // a platform without devices
    }
    for (const cl::Device& d : devices) {
      OpenClDeviceInfo info;
      info.index = static_cast<int>(out.size());
      info.device = d;
      info.platform = platform.getInfo<CL_PLATFORM_NAME>();
      info.name = d.getInfo<CL_DEVICE_NAME>();
      info.type = d.getInfo<CL_DEVICE_TYPE>();
      info.rank = Rank(info.type);
      info.type_name = (info.type & CL_DEVICE_TYPE_GPU) ? "GPU"
                       : (info.type & CL_DEVICE_TYPE_ACCELERATOR)
                           ? "accelerator"
                       : (info.type & CL_DEVICE_TYPE_CPU) ? "CPU"
                                                          : "other";
      info.global_memory_bytes = d.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
      info.driver = fmt::format("{} ({})", d.getInfo<CL_DRIVER_VERSION>(),
                                d.getInfo<CL_DEVICE_VERSION>());
      out.push_back(info);
    }
  }
  if (out.empty() && why) *why = "no OpenCL device";
  return out;
}

}  // namespace obsfm::opencl
