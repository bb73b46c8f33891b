#version 450
// The matching kernel (shaders/include/match_kernels.h), one SPIR-V module
// a kernel: CMake compiles this file once a kernel with
// -DOBSFM_ONLY_<kernel>.
#extension GL_GOOGLE_include_directive : require
#include "match_kernels.h"
