#pragma once

#include "obsfm/compute/registry.h"

namespace obsfm::host {

// Registers the GPU runtimes this build has (Vulkan, OpenCL; a runtime not
// built says so when listed) and their implementations of library
// interfaces. Called once by each program's entry point; the library itself
// never includes host/.
void RegisterComputeBackends(ComputeRegistry& registry);

// A registry of its own with this build's backends, made on first use: for
// tests and tools that leave the program's default registry alone.
const ComputeRegistry& BuiltRegistry();

}  // namespace obsfm::host
