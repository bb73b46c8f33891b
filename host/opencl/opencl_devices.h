#pragma once

#include <string>
#include <vector>

#include "opencl/opencl_config.h"

namespace obsfm::cl_host {

struct OpenClDeviceInfo {
  int index = 0;  // over all platforms
  cl::Device device;
  std::string platform;
  std::string name;
  std::string type_name;  // "GPU", "CPU", "accelerator"
  cl_device_type type = 0;
  uint64_t global_memory_bytes = 0;
  std::string driver;  // driver and device version
};

// Every device of every platform; empty when there is no ICD (the error is
// returned in `why`).
std::vector<OpenClDeviceInfo> ListOpenClDevices(std::string* why = nullptr);

// GPU > accelerator > CPU, or the device `request` names (index or name
// substring); -1 when none fits.
int ChooseOpenClDevice(const std::vector<OpenClDeviceInfo>& devices,
                       const std::string& request = "");

}  // namespace obsfm::cl_host
