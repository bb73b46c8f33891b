// Parameters of the matching kernel (match_kernels.h): scalar fields only,
// so the GLSL push-constant block, the OpenCL struct argument and the
// host's C++ struct (host/gpu_match/) share one layout (84 bytes, within
// Vulkan's guaranteed 128 of push constants).
#ifndef OBSFM_MATCH_PARAMS_H_
#define OBSFM_MATCH_PARAMS_H_

#include "obsfm_kernel.h"  // OBSFM_GROUP_SIZE

// Descriptors a tile (rows of the query tile, columns of a data tile).
#define OBSFM_MATCH_TILE 64
// 32 words (128 bytes) a descriptor.
#define OBSFM_MATCH_WORDS 32

// The two best data descriptors of every query descriptor: groups cover
// query_tiles x chunks, a chunk chunk_tiles data tiles; each writes three
// ints a query (best dot, second dot, best index; -1 none) at
// partials[3 (partial_offset + query chunks + chunk)]. Guided (guided =
// 1): candidates off the epipolar band of E (row-major, e0..e8) are left
// out; points (x, y pairs) of the queries from query_points, of the data
// from data_points; query_is_first says which side E maps from.
#define match_scan_PARAMS \
  int n_query;            \
  int n_data;             \
  int query_tiles;        \
  int data_tiles;         \
  int chunk_tiles;        \
  int chunks;             \
  int partial_offset;     \
  int guided;             \
  int query_is_first;     \
  int query_points;       \
  int data_points;        \
  float e0;               \
  float e1;               \
  float e2;               \
  float e3;               \
  float e4;               \
  float e5;               \
  float e6;               \
  float e7;               \
  float e8;               \
  float max_distance_sq;

#endif  // OBSFM_MATCH_PARAMS_H_
