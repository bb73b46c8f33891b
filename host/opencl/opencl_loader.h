#pragma once

#include <string>

namespace obsfm::opencl {

// Why the OpenCL ICD loader could not be opened ("" when it was). The
// OpenCL C functions obsfm calls are defined in opencl_loader.cc and
// forward to it.
std::string OpenClLoaderError();

}  // namespace obsfm::opencl
