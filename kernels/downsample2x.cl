// 2x downsample (as shaders/downsample2x.comp): every other pixel.
#include "image_kernels.h"

__kernel void downsample2x(__global const float* src, __global float* dst,
                           int width, int height) {
  const int x = get_global_id(0);
  const int y = get_global_id(1);
  const int out_width = OBSFM_HALF_SIZE(width);
  if (x >= out_width || y >= OBSFM_HALF_SIZE(height)) return;
  dst[y * out_width + x] = src[(2 * y) * width + 2 * x];
}
