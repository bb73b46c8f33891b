// Descriptor matching: the two best data descriptors of every query
// descriptor by exact dot products, never the whole N1 x N2 matrix.
// A group takes a tile of 64 queries and a chunk of data tiles of 64; its
// 256 items are 16 x 16, item (tx, ty) computing queries 4 ty .. 4 ty + 3
// against data columns tx + 16 c (c < 4) of every data tile, a 4 x 4 block
// of dot products of uint8 descriptors packed 4 a word. Sums of uint8
// products stay below 2^23: exact in any order on every backend. Each
// item keeps its queries' two best in index order (ties to the lower
// index), the 16 items of a query merge theirs in a tree (a merge whose
// result does not depend on the order), and the group writes one partial
// a query and chunk, which the host merges the same way.
#ifndef OBSFM_MATCH_KERNELS_H_
#define OBSFM_MATCH_KERNELS_H_

#include "match_numerics.h"
#include "match_params.h"

// Four-word vectors a descriptor, and a tile.
#define OBSFM_MATCH_VECTORS (OBSFM_MATCH_WORDS / 4)
#define OBSFM_MATCH_TILE_VECTORS (OBSFM_MATCH_TILE * OBSFM_MATCH_VECTORS)

// Candidate (dot, index) of data in increasing index order into query r's
// two best.
#define OBSFM_MATCH_ADD(r, dot, index) \
  if (dot > best1[r]) {                \
    best2[r] = best1[r];               \
    best1[r] = dot;                    \
    best_index[r] = index;             \
  } else if (dot > best2[r]) {         \
    best2[r] = dot;                    \
  }

// Another item's two best (f, s, i) of query r into this item's: the
// second of the union is the larger second or the smaller first; ties of
// the first go to the lower index.
#define OBSFM_MATCH_MERGE(r, f, s, i)                                 \
  {                                                                   \
    const int second = max(max(best2[r], s), min(best1[r], f));       \
    if (f > best1[r] || (f == best1[r] && i >= 0 &&                   \
                         (best_index[r] < 0 || i < best_index[r]))) { \
      best_index[r] = i;                                              \
    }                                                                 \
    best1[r] = max(best1[r], f);                                      \
    best2[r] = second;                                                \
  }

// The 4 x 4 block's dot products as scalars: a local array indexed in
// loops may live in memory instead of registers (lavapipe puts it there).
#define OBSFM_MATCH_DECLARE_ROW(r) \
  uint acc##r##0 = 0u;             \
  uint acc##r##1 = 0u;             \
  uint acc##r##2 = 0u;             \
  uint acc##r##3 = 0u;

// Word `comp` of the vectors qa..qd (queries) and da..dd (data) into the
// block.
#define OBSFM_MATCH_WORD(comp) \
  {                            \
    const uint a0 = qa.comp;   \
    const uint a1 = qb.comp;   \
    const uint a2 = qc.comp;   \
    const uint a3 = qd.comp;   \
    const uint b0 = da.comp;   \
    const uint b1 = db.comp;   \
    const uint b2 = dc.comp;   \
    const uint b3 = dd.comp;   \
    OBSFM_MATCH_WORD_PRODUCTS  \
  }

#if defined(OBSFM_DOT4)
// The words a0..a3 (queries) and b0..b3 (data) into the block, four byte
// products summed by one instruction (match.comp).
#define OBSFM_MATCH_DOT(r, c) acc##r##c += obsfm_udot4x8(a##r, b##c, 0);
#define OBSFM_MATCH_WORD_PRODUCTS \
  OBSFM_MATCH_DOT(0, 0)           \
  OBSFM_MATCH_DOT(0, 1)           \
  OBSFM_MATCH_DOT(0, 2)           \
  OBSFM_MATCH_DOT(0, 3)           \
  OBSFM_MATCH_DOT(1, 0)           \
  OBSFM_MATCH_DOT(1, 1)           \
  OBSFM_MATCH_DOT(1, 2)           \
  OBSFM_MATCH_DOT(1, 3)           \
  OBSFM_MATCH_DOT(2, 0)           \
  OBSFM_MATCH_DOT(2, 1)           \
  OBSFM_MATCH_DOT(2, 2)           \
  OBSFM_MATCH_DOT(2, 3)           \
  OBSFM_MATCH_DOT(3, 0)           \
  OBSFM_MATCH_DOT(3, 1)           \
  OBSFM_MATCH_DOT(3, 2)           \
  OBSFM_MATCH_DOT(3, 3)
#else
// The words a0..a3 (queries) and b0..b3 (data) into the block, byte by
// byte.
#define OBSFM_MATCH_WORD_PRODUCTS \
  OBSFM_MATCH_BYTE(0u)            \
  OBSFM_MATCH_BYTE(8u)            \
  OBSFM_MATCH_BYTE(16u)           \
  OBSFM_MATCH_BYTE(24u)

// Byte `shift / 8` of the words a0..a3 (queries) and b0..b3 (data) into
// the block.
#define OBSFM_MATCH_BYTE(shift)           \
  {                                       \
    const uint x0 = (a0 >> shift) & 255u; \
    const uint x1 = (a1 >> shift) & 255u; \
    const uint x2 = (a2 >> shift) & 255u; \
    const uint x3 = (a3 >> shift) & 255u; \
    const uint y0 = (b0 >> shift) & 255u; \
    const uint y1 = (b1 >> shift) & 255u; \
    const uint y2 = (b2 >> shift) & 255u; \
    const uint y3 = (b3 >> shift) & 255u; \
    acc00 += x0 * y0;                     \
    acc01 += x0 * y1;                     \
    acc02 += x0 * y2;                     \
    acc03 += x0 * y3;                     \
    acc10 += x1 * y0;                     \
    acc11 += x1 * y1;                     \
    acc12 += x1 * y2;                     \
    acc13 += x1 * y3;                     \
    acc20 += x2 * y0;                     \
    acc21 += x2 * y1;                     \
    acc22 += x2 * y2;                     \
    acc23 += x2 * y3;                     \
    acc30 += x3 * y0;                     \
    acc31 += x3 * y1;                     \
    acc32 += x3 * y2;                     \
    acc33 += x3 * y3;                     \
  }
#endif

// Candidate (query r, data j) with dot product `dot`, unless off the
// epipolar band of a guided pair (the line from the first image's point).
#define OBSFM_MATCH_CANDIDATE(r, j, dot)                                       \
  if (q0 + ty * 4 + r < n_query) {                                             \
    int outside = 0;                                                           \
    if (p.guided != 0) {                                                       \
      outside = p.query_is_first != 0                                          \
                    ? obsfm_outside_band(line0[r], line1[r], line2[r], data_x, \
                                         data_y, p.max_distance_sq)            \
                    : obsfm_outside_band(d0, d1, d2, query_x[r], query_y[r],   \
                                         p.max_distance_sq);                   \
    }                                                                          \
    if (outside == 0) {                                                        \
      const int value = OBSFM_INT(dot);                                        \
      OBSFM_MATCH_ADD(r, value, j)                                             \
    }                                                                          \
  }

// Column c of the block (data tx + 16 c of the tile) into the four
// queries' two best, in index order.
#define OBSFM_MATCH_COLUMN(c, dot0, dot1, dot2, dot3)                         \
  {                                                                           \
    const int j = tile * OBSFM_MATCH_TILE + tx + 16 * c;                      \
    if (j < p.n_data) {                                                       \
      const int at = p.guided != 0 ? p.data_points + j : 0;                   \
      const float data_x = points[2 * at];                                    \
      const float data_y = points[2 * at + 1];                                \
      const float d0 = obsfm_epipolar_line(p.e0, p.e1, p.e2, data_x, data_y); \
      const float d1 = obsfm_epipolar_line(p.e3, p.e4, p.e5, data_x, data_y); \
      const float d2 = obsfm_epipolar_line(p.e6, p.e7, p.e8, data_x, data_y); \
      OBSFM_MATCH_CANDIDATE(0, j, dot0)                                       \
      OBSFM_MATCH_CANDIDATE(1, j, dot1)                                       \
      OBSFM_MATCH_CANDIDATE(2, j, dot2)                                       \
      OBSFM_MATCH_CANDIDATE(3, j, dot3)                                       \
    }                                                                         \
  }

// One step of the tree over tx: items tx in [half, 2 half) leave their two
// best in the data tile's memory (a vector a query and item), items below
// half take them in. Barriers
// in uniform control flow only.
#define OBSFM_MATCH_REDUCE_STEP(half)                   \
  if (tx >= half && tx < 2 * half) {                    \
    for (int r = 0; r < 4; ++r) {                       \
      const int slot = (ty * 4 + r) * half + tx - half; \
      data_tile[slot].x = OBSFM_UINT(best1[r]);         \
      data_tile[slot].y = OBSFM_UINT(best2[r]);         \
      data_tile[slot].z = OBSFM_UINT(best_index[r]);    \
    }                                                   \
  }                                                     \
  OBSFM_BARRIER();                                      \
  if (tx < half) {                                      \
    for (int r = 0; r < 4; ++r) {                       \
      const int slot = (ty * 4 + r) * half + tx;        \
      const int f = OBSFM_INT(data_tile[slot].x);       \
      const int s = OBSFM_INT(data_tile[slot].y);       \
      const int i = OBSFM_INT(data_tile[slot].z);       \
      OBSFM_MATCH_MERGE(r, f, s, i)                     \
    }                                                   \
  }                                                     \
  OBSFM_BARRIER();

// The tile's descriptors into shared memory as [vector][row], so that
// neighbouring items read neighbouring vectors.
#define OBSFM_MATCH_LOAD_TILE(tile, source, first_row, n)                 \
  for (int k = 0; k < OBSFM_MATCH_TILE_VECTORS / OBSFM_GROUP_SIZE; ++k) { \
    const int e = t + OBSFM_GROUP_SIZE * k;                               \
    const int row = e / OBSFM_MATCH_VECTORS;                              \
    const int v = e % OBSFM_MATCH_VECTORS;                                \
    const int global_row = (first_row) + row;                             \
    tile[v * OBSFM_MATCH_TILE + row] =                                    \
        global_row < (n) ? source[global_row * OBSFM_MATCH_VECTORS + v]   \
                         : OBSFM_UINT4_ZERO;                              \
  }

#define match_scan_BUFFERS(B)   \
  B(0, R, OBSFM_UINT4, queries) \
  B(1, R, OBSFM_UINT4, data) B(2, R, float, points) B(3, W, int, partials)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_match_scan)
OBSFM_SHARED_GLSL(OBSFM_UINT4 query_tile[OBSFM_MATCH_TILE_VECTORS])
OBSFM_SHARED_GLSL(OBSFM_UINT4 data_tile[OBSFM_MATCH_TILE_VECTORS])
OBSFM_KERNEL(match_scan) {
  OBSFM_SHARED_CL(OBSFM_UINT4 query_tile[OBSFM_MATCH_TILE_VECTORS])
  OBSFM_SHARED_CL(OBSFM_UINT4 data_tile[OBSFM_MATCH_TILE_VECTORS])
  const int t = OBSFM_LOCAL_ID;
  const int tx = t % 16;
  const int ty = t / 16;
  // The grid may hold more groups than work (obsfm_kernel.h): their chunk
  // is past the last, so they loop over no tile and write nothing.
  const int group = OBSFM_GROUP_ID;
  const int chunk = group / p.query_tiles;
  const int q0 = (group % p.query_tiles) * OBSFM_MATCH_TILE;
  const int first_tile = chunk * p.chunk_tiles;
  int end_tile = first_tile + p.chunk_tiles;
  if (end_tile > p.data_tiles) end_tile = p.data_tiles;
  const int n_query = chunk < p.chunks ? p.n_query : 0;
  OBSFM_MATCH_LOAD_TILE(query_tile, queries, q0, n_query)

  int best1[4];
  int best2[4];
  int best_index[4];
  float query_x[4];
  float query_y[4];
  float line0[4];
  float line1[4];
  float line2[4];
  for (int r = 0; r < 4; ++r) {
    best1[r] = -1;
    best2[r] = -1;
    best_index[r] = -1;
    const int q = q0 + ty * 4 + r;
    // Unguided, the points buffer is a stand-in of 4 floats: index 0.
    const int at = p.guided != 0 && q < n_query ? p.query_points + q : 0;
    query_x[r] = points[2 * at];
    query_y[r] = points[2 * at + 1];
    line0[r] = obsfm_epipolar_line(p.e0, p.e1, p.e2, query_x[r], query_y[r]);
    line1[r] = obsfm_epipolar_line(p.e3, p.e4, p.e5, query_x[r], query_y[r]);
    line2[r] = obsfm_epipolar_line(p.e6, p.e7, p.e8, query_x[r], query_y[r]);
  }

  for (int tile = first_tile; tile < end_tile; ++tile) {
    OBSFM_BARRIER();  // the previous data tile is read
    OBSFM_MATCH_LOAD_TILE(data_tile, data, tile * OBSFM_MATCH_TILE, p.n_data)
    OBSFM_BARRIER();
    OBSFM_MATCH_DECLARE_ROW(0)
    OBSFM_MATCH_DECLARE_ROW(1)
    OBSFM_MATCH_DECLARE_ROW(2)
    OBSFM_MATCH_DECLARE_ROW(3)
    for (int v = 0; v < OBSFM_MATCH_VECTORS; ++v) {
      // Four words of four queries and four data descriptors: few loads
      // (software drivers gather each one lane by lane).
      const int at_query = v * OBSFM_MATCH_TILE + ty * 4;
      const int at_data = v * OBSFM_MATCH_TILE + tx;
      const OBSFM_UINT4 qa = query_tile[at_query];
      const OBSFM_UINT4 qb = query_tile[at_query + 1];
      const OBSFM_UINT4 qc = query_tile[at_query + 2];
      const OBSFM_UINT4 qd = query_tile[at_query + 3];
      const OBSFM_UINT4 da = data_tile[at_data];
      const OBSFM_UINT4 db = data_tile[at_data + 16];
      const OBSFM_UINT4 dc = data_tile[at_data + 32];
      const OBSFM_UINT4 dd = data_tile[at_data + 48];
      OBSFM_MATCH_WORD(x)
      OBSFM_MATCH_WORD(y)
      OBSFM_MATCH_WORD(z)
      OBSFM_MATCH_WORD(w)
    }
    OBSFM_MATCH_COLUMN(0, acc00, acc10, acc20, acc30)
    OBSFM_MATCH_COLUMN(1, acc01, acc11, acc21, acc31)
    OBSFM_MATCH_COLUMN(2, acc02, acc12, acc22, acc32)
    OBSFM_MATCH_COLUMN(3, acc03, acc13, acc23, acc33)
  }

  OBSFM_BARRIER();  // the data tile's memory holds the reduction
  OBSFM_MATCH_REDUCE_STEP(8)
  OBSFM_MATCH_REDUCE_STEP(4)
  OBSFM_MATCH_REDUCE_STEP(2)
  OBSFM_MATCH_REDUCE_STEP(1)
  if (tx == 0) {
    for (int r = 0; r < 4; ++r) {
      const int q = q0 + ty * 4 + r;
      if (q >= n_query) continue;
      const int slot = (p.partial_offset + q * p.chunks + chunk) * 3;
      partials[slot] = best1[r];
      partials[slot + 1] = best2[r];
      partials[slot + 2] = best_index[r];
    }
  }
}
#endif

#endif  // OBSFM_MATCH_KERNELS_H_
