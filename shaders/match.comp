#version 450
// The matching kernel (shaders/include/match_kernels.h), one SPIR-V module
// a kernel: CMake compiles this file once a kernel with
// -DOBSFM_ONLY_<kernel>, and match_scan again with -DOBSFM_DOT4.
#extension GL_GOOGLE_include_directive : require
#if defined(OBSFM_DOT4)
// The variant for devices with VK_KHR_shader_integer_dot_product: OpUDot
// (4451) on four bytes packed in a word. glslang 12 has no GLSL built-in
// for it, so it is declared as a SPIR-V instruction with its capabilities
// DotProductInput4x8BitPacked (6018) and DotProduct (6019).
#extension GL_EXT_spirv_intrinsics : require
spirv_instruction(extensions = ["SPV_KHR_integer_dot_product"],
                  capabilities = [ 6018, 6019 ], id = 4451) uint
    obsfm_udot4x8(uint a, uint b, spirv_literal int packed_format);
#endif
#include "match_kernels.h"
