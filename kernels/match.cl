// The matching kernel, the same body as the Vulkan shader
// (shaders/include/match_kernels.h): one program.
#include "match_kernels.h"
