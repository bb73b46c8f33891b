#version 450
// 2x downsample: every other pixel from (0, 0).
#extension GL_GOOGLE_include_directive : require
#include "image_kernels.h"

layout(local_size_x = OBSFM_IMAGE_GROUP_SIZE,
       local_size_y = OBSFM_IMAGE_GROUP_SIZE) in;

layout(std430, binding = 0) readonly buffer Source { float src[]; };
layout(std430, binding = 1) writeonly buffer Destination { float dst[]; };

layout(push_constant) uniform Params {
  int width;  // of the source
  int height;
}
p;

void main() {
  const int x = int(gl_GlobalInvocationID.x);
  const int y = int(gl_GlobalInvocationID.y);
  const int out_width = OBSFM_HALF_SIZE(p.width);
  if (x >= out_width || y >= OBSFM_HALF_SIZE(p.height)) return;
  dst[y * out_width + x] = src[(2 * y) * p.width + 2 * x];
}
