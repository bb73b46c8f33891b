// Parameters of the SIFT and compaction kernels (sift_kernels.h,
// compact_kernels.h): scalar fields only, so the GLSL push-constant block,
// the OpenCL struct argument and the host's C++ struct
// (host/gpu_sift/sift_kernels.h) share one layout.
#ifndef OBSFM_SIFT_PARAMS_H_
#define OBSFM_SIFT_PARAMS_H_

#include "obsfm_kernel.h"  // OBSFM_GROUP_SIZE

// 8-bit image (packed 4 a word, rows of image_width bytes) to floats
// through a 256-entry table, from the region (x0, y0, in_width x
// in_height), upsampled 2x (VLFeat's copy_and_upsample_rows) when
// `upsample`; written at dst_offset.
#define sift_ingest_PARAMS \
  int image_width;         \
  int x0;                  \
  int y0;                  \
  int in_width;            \
  int in_height;           \
  int upsample;            \
  int dst_offset;

// A float region (x0, y0, width x height) of an image src_width wide.
#define sift_crop_PARAMS \
  int src_width;         \
  int x0;                \
  int y0;                \
  int width;             \
  int height;

// One pass of VLFeat's Gaussian (vl_imconvcol_vf): the columns of a
// width x height plane, written transposed; weights[0..2 radius] as VLFeat
// computes them. Work-items: one per 4 x 4 outputs, row by row.
#define sift_blur_PARAMS \
  int width;             \
  int height;            \
  int radius;            \
  int src_offset;        \
  int dst_offset;

// dog[l] = gauss[l + 1] - gauss[l], l < levels, planes of `pixels`.
#define sift_dog_PARAMS \
  int pixels;           \
  int levels;

// Extrema flags of DoG levels 1..levels (VLFeat's scan), 0 on borders.
#define sift_extrema_PARAMS \
  int width;                \
  int height;               \
  int levels;               \
  float threshold;

// Refinement of candidates (items: flag index * 4) within a tile whose
// core (kept keypoints) is [core_x0, core_x1) x [core_y0, core_y1).
#define sift_refine_PARAMS \
  int count;               \
  int width;               \
  int height;              \
  int levels;              \
  float peak_threshold;    \
  float edge_threshold;    \
  float sigma0;            \
  float octave_resolution; \
  float core_x0;           \
  float core_y0;           \
  float core_x1;           \
  float core_y1;

// Gradient magnitude and angle of Gaussian levels 1..levels.
#define sift_gradient_PARAMS \
  int width;                 \
  int height;                \
  int levels;

// Orientations of kept keypoints (kept: candidate index * 4).
#define sift_orientation_PARAMS \
  int count;                    \
  int width;                    \
  int height;                   \
  int max_orientations;         \
  int upright;

// Raw descriptors of features (features: kept index * 4 + orientation),
// 16 work-items a feature.
#define sift_descriptor_PARAMS \
  int count;                   \
  int width;                   \
  int height;

// Raw descriptors to bytes.
#define sift_finish_PARAMS \
  int count;               \
  int root_sift;

// The next octave's base: level `level` of a tile at even pixels, for the
// next octave's pixels [x_begin, x_end) x [y_begin, y_end).
#define sift_downsample_PARAMS \
  int tile_width;              \
  int level_offset;            \
  int rx0;                     \
  int ry0;                     \
  int x_begin;                 \
  int y_begin;                 \
  int x_end;                   \
  int y_end;                   \
  int base_width;

// The numerics of sift_numerics.h on the device, for their tests:
// `function` 0 fast_atan2(in[2i], in[2i+1]), 1 fast_sqrt(in[i]),
// 2 fast_expn(in[i]), 3 sin(in[i]), 4 cos(in[i]), 5 gradient angle
// (in[2i], in[2i+1]), 6 orientation peaks of in[36i..] to out[5i..] (4
// angles, then their number), 7 exp2(in[i]), 8 the fp32 multiply-add rate
// (in[0] steps of 32 fma on in[1]), 9 a copy of in[4i..4i+3] (the copy
// bandwidth; both for tools/bench).
#define sift_probe_PARAMS \
  int count;              \
  int function;

// Ordered compaction of counts (compact_kernels.h): blocks of
// OBSFM_COMPACT_BLOCK counts.
#define compact_count_PARAMS int n;
#define compact_scan_PARAMS int blocks;
#define compact_write_PARAMS int n;

// Counts a compaction block holds: 16 for each of the group's work-items.
#define OBSFM_COMPACT_PER_ITEM 16
#define OBSFM_COMPACT_BLOCK (OBSFM_GROUP_SIZE * OBSFM_COMPACT_PER_ITEM)

// Floats of one candidate record: ix, iy, is, offsets b0 b1 b2, sigma.
#define OBSFM_SIFT_RECORD 8

#endif  // OBSFM_SIFT_PARAMS_H_
