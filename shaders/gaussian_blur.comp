#version 450
// One pass of the separable Gaussian blur: along rows (kAxis = 0) or
// columns (kAxis = 1), borders clamped; weights[0..radius] is the half
// kernel (weights[k] for offsets +-k), normalised by the host.
#extension GL_GOOGLE_include_directive : require
#include "image_kernels.h"

layout(local_size_x = OBSFM_IMAGE_GROUP_SIZE,
       local_size_y = OBSFM_IMAGE_GROUP_SIZE) in;
layout(constant_id = 0) const int kAxis = 0;

layout(std430, binding = 0) readonly buffer Source { float src[]; };
layout(std430, binding = 1) writeonly buffer Destination { float dst[]; };
layout(std430, binding = 2) readonly buffer Weights { float weights[]; };

layout(push_constant) uniform Params {
  int width;
  int height;
  int radius;
}
p;

void main() {
  const int x = int(gl_GlobalInvocationID.x);
  const int y = int(gl_GlobalInvocationID.y);
  if (x >= p.width || y >= p.height) return;
  float sum = 0.0;
  for (int k = -p.radius; k <= p.radius; ++k) {
    const int xx = kAxis == 0 ? OBSFM_CLAMP_INDEX(x + k, p.width) : x;
    const int yy = kAxis == 0 ? y : OBSFM_CLAMP_INDEX(y + k, p.height);
    sum += weights[abs(k)] * src[yy * p.width + xx];
  }
  dst[y * p.width + x] = sum;
}
