#pragma once

#include <string>
#include <vector>

#include "host/opencl/opencl_config.h"

namespace obsfm::opencl {

struct OpenClDeviceInfo {
  int index = 0;  // over all platforms
  cl::Device device;
  std::string platform;
  std::string name;
  std::string type_name;  // "GPU", "CPU", "accelerator"
  cl_device_type type = 0;
  uint64_t global_memory_bytes = 0;
  std::string driver;  // driver and device version
  int rank = 0;        // preference: GPU 0 > accelerator > CPU
};

// Every device of every platform; empty when there is no ICD (the error is
// returned in `why`).
std::vector<OpenClDeviceInfo> ListOpenClDevices(std::string* why = nullptr);

}  // namespace obsfm::opencl
