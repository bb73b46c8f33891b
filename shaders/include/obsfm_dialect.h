// One source, three compilers: the macros that let the numerics headers and
// kernel bodies under shaders/include/ compile as GLSL (glslang, Vulkan), as
// OpenCL C, and as C++ (the test oracle, and the CPU path's quantiser).
// Scalar code only: int, uint, float, fixed-size local arrays, loops.
//
// Rules for code written against this header:
// - casts through OBSFM_INT / OBSFM_UINT / OBSFM_FLOAT (GLSL has no C casts);
// - float locals declared OBSFM_PRECISE: no fused multiply-add, so every
//   backend rounds as the C++ and VLFeat code do;
// - arrays passed to functions as `OBSFM_INOUT float name[N]`;
// - functions declared OBSFM_FN;
// - four-word vectors (kernels only) as OBSFM_UINT4 and OBSFM_FLOAT4,
//   components .x .y .z .w; OBSFM_LOAD4 / OBSFM_STORE4 four consecutive
//   floats of a buffer at any index.
#ifndef OBSFM_DIALECT_H_
#define OBSFM_DIALECT_H_

#if defined(VULKAN) || defined(GL_SPIRV)
#define OBSFM_GLSL 1
#elif defined(__OPENCL_VERSION__) || defined(__OPENCL_C_VERSION__)
#define OBSFM_OPENCL 1
#else
#define OBSFM_CPP 1
#endif

#if defined(OBSFM_GLSL)
#define OBSFM_FN
#define OBSFM_INOUT inout
#define OBSFM_PRECISE precise
#define OBSFM_INT(x) int(x)
#define OBSFM_UINT(x) uint(x)
#define OBSFM_FLOAT(x) float(x)
#define OBSFM_AS_INT(f) floatBitsToInt(f)
#define OBSFM_AS_FLOAT(i) intBitsToFloat(i)
#define OBSFM_FABS(x) abs(x)
#define OBSFM_FLOOR(x) floor(x)
#define OBSFM_SQRT(x) sqrt(x)
#define OBSFM_UINT4 uvec4
#define OBSFM_UINT4_ZERO uvec4(0u)
#define OBSFM_FLOAT4 vec4
#define OBSFM_FLOAT4_ZERO vec4(0.0)
#define OBSFM_MAKE_FLOAT4(a, b, c, d) vec4(a, b, c, d)
#define OBSFM_LOAD4(buf, i) \
  vec4(buf[i], buf[(i) + 1], buf[(i) + 2], buf[(i) + 3])
#define OBSFM_STORE4(buf, i, v)    \
  {                                \
    const int obsfm_at = (i);      \
    const vec4 obsfm_v = (v);      \
    buf[obsfm_at] = obsfm_v.x;     \
    buf[obsfm_at + 1] = obsfm_v.y; \
    buf[obsfm_at + 2] = obsfm_v.z; \
    buf[obsfm_at + 3] = obsfm_v.w; \
  }
#elif defined(OBSFM_OPENCL)
#pragma OPENCL FP_CONTRACT OFF
#define OBSFM_FN static inline
#define OBSFM_INOUT
#define OBSFM_PRECISE
#define OBSFM_INT(x) ((int)(x))
#define OBSFM_UINT(x) ((uint)(x))
#define OBSFM_FLOAT(x) ((float)(x))
#define OBSFM_AS_INT(f) as_int(f)
#define OBSFM_AS_FLOAT(i) as_float(i)
#define OBSFM_FABS(x) fabs(x)
#define OBSFM_FLOOR(x) floor(x)
#define OBSFM_SQRT(x) sqrt(x)
#define OBSFM_UINT4 uint4
#define OBSFM_UINT4_ZERO ((uint4)(0u))
#define OBSFM_FLOAT4 float4
#define OBSFM_FLOAT4_ZERO ((float4)(0.0f))
#define OBSFM_MAKE_FLOAT4(a, b, c, d) ((float4)((a), (b), (c), (d)))
#define OBSFM_LOAD4(buf, i) vload4(0, (buf) + (i))
#define OBSFM_STORE4(buf, i, v) vstore4((v), 0, (buf) + (i))
#else
#include <cmath>
#include <cstdint>
#include <cstring>
#define OBSFM_FN inline
#define OBSFM_INOUT
#define OBSFM_PRECISE
#define OBSFM_INT(x) static_cast<int>(x)
#define OBSFM_UINT(x) static_cast<uint>(x)
#define OBSFM_FLOAT(x) static_cast<float>(x)
#define OBSFM_AS_INT(f) obsfm_cpp_as_int(f)
#define OBSFM_AS_FLOAT(i) obsfm_cpp_as_float(i)
#define OBSFM_FABS(x) std::fabs(x)
#define OBSFM_FLOOR(x) std::floor(x)
#define OBSFM_SQRT(x) std::sqrt(x)
using uint = unsigned int;
inline int obsfm_cpp_as_int(float f) {
  int i;
  std::memcpy(&i, &f, sizeof(i));
  return i;
}
inline float obsfm_cpp_as_float(int i) {
  float f;
  std::memcpy(&f, &i, sizeof(f));
  return f;
}
#endif

#endif  // OBSFM_DIALECT_H_
