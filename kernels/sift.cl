// The SIFT and compaction kernels, the same bodies as the Vulkan shaders
// (shaders/include/sift_kernels.h, compact_kernels.h): one program.
#include "compact_kernels.h"
#include "sift_kernels.h"
