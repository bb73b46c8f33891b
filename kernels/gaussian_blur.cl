// One pass of the separable Gaussian blur (as shaders/gaussian_blur.comp):
// along rows (AXIS 0, a -D option) or columns (AXIS 1), borders clamped;
// weights[0..radius] is the half kernel, normalised by the host.
#include "image_kernels.h"

#ifndef AXIS
#define AXIS 0
#endif

__kernel void gaussian_blur(__global const float* src, __global float* dst,
                            __constant float* weights, int width, int height,
                            int radius) {
  const int x = get_global_id(0);
  const int y = get_global_id(1);
  if (x >= width || y >= height) return;
  float sum = 0.0f;
  for (int k = -radius; k <= radius; ++k) {
    const int xx = AXIS == 0 ? OBSFM_CLAMP_INDEX(x + k, width) : x;
    const int yy = AXIS == 0 ? y : OBSFM_CLAMP_INDEX(y + k, height);
    sum += weights[abs(k)] * src[yy * width + xx];
  }
  dst[y * width + x] = sum;
}
