// Shared numerics of the image kernels: included by the GLSL shaders
// (shaders/*.comp), the OpenCL kernels (kernels/*.cl) and the C++ CPU
// reference (src/obsfm/feature/image_ops.cc), so all three index and clamp
// the same way. Macros only: valid GLSL, OpenCL C and C++.
#ifndef OBSFM_IMAGE_KERNELS_H_
#define OBSFM_IMAGE_KERNELS_H_

// Work-group size of the 2D image kernels (x and y).
#define OBSFM_IMAGE_GROUP_SIZE 16

// Longest half-width of a blur kernel (weights buffer length - 1).
#define OBSFM_BLUR_MAX_RADIUS 256

// Borders replicate the edge pixel (clamp to edge).
#define OBSFM_CLAMP_INDEX(i, n) ((i) < 0 ? 0 : ((i) >= (n) ? (n)-1 : (i)))

// Output size of the 2x downsample: every other pixel from (0, 0), as
// VLFeat and SiftGPU build the next octave.
#define OBSFM_HALF_SIZE(n) (((n) + 1) / 2)

#endif  // OBSFM_IMAGE_KERNELS_H_
