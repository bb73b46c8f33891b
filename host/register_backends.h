#pragma once

#include "obsfm/compute/registry.h"

namespace obsfm::host {

// Registers the GPU runtimes this build has (Vulkan, OpenCL; a runtime not
// built says so when listed) and their implementations of library
// interfaces. Called once by each program's entry point; the library itself
// never includes host/.
void RegisterComputeBackends(ComputeRegistry& registry);

}  // namespace obsfm::host
