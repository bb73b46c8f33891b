#version 450
// The SIFT and compaction kernels (shaders/include/sift_kernels.h,
// compact_kernels.h), one SPIR-V module each: CMake compiles this file once
// a kernel with -DOBSFM_ONLY_<kernel>.
#extension GL_GOOGLE_include_directive : require
#include "compact_kernels.h"
#include "sift_kernels.h"
