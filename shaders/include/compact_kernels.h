// Ordered compaction, the same output run after run (no append atomics):
// counts[i] (0..3) items for each index i become items[offset_i + j] =
// 4 i + j, offset_i the sum of the counts before i. Three passes:
// compact_count (a sum per block of OBSFM_COMPACT_BLOCK counts),
// compact_scan (one group: exclusive sums of the blocks and the total),
// compact_write. Barriers only in uniform control flow.
#ifndef OBSFM_COMPACT_KERNELS_H_
#define OBSFM_COMPACT_KERNELS_H_

#include "obsfm_kernel.h"
#include "sift_params.h"

// This work-item's OBSFM_COMPACT_PER_ITEM counts from `first` summed into
// scratch[t], then a barrier (every item of the group reaches it).
#define OBSFM_COMPACT_ITEM_SUM                                           \
  const int t = OBSFM_LOCAL_ID;                                          \
  const int first =                                                      \
      OBSFM_GROUP_ID * OBSFM_COMPACT_BLOCK + t * OBSFM_COMPACT_PER_ITEM; \
  uint sum = 0u;                                                         \
  for (int k = 0; k < OBSFM_COMPACT_PER_ITEM; ++k) {                     \
    if (first + k < p.n) sum += counts[first + k];                       \
  }                                                                      \
  scratch[t] = sum;                                                      \
  OBSFM_BARRIER();

#define compact_count_BUFFERS(B) B(0, R, uint, counts) B(1, W, uint, sums)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_compact_count)
OBSFM_SHARED_GLSL(uint scratch[OBSFM_GROUP_SIZE])
OBSFM_KERNEL(compact_count) {
  OBSFM_SHARED_CL(uint scratch[OBSFM_GROUP_SIZE])
  OBSFM_COMPACT_ITEM_SUM
  // The grid may hold more groups than blocks (obsfm_kernel.h).
  if (t == 0 && OBSFM_GROUP_ID * OBSFM_COMPACT_BLOCK < p.n) {
    uint total = 0u;
    for (int k = 0; k < OBSFM_GROUP_SIZE; ++k) total += scratch[k];
    sums[OBSFM_GROUP_ID] = total;
  }
}
#endif

#define compact_scan_BUFFERS(B) B(0, RW, uint, sums) B(1, W, uint, total)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_compact_scan)
OBSFM_SHARED_GLSL(uint scratch[OBSFM_GROUP_SIZE])
OBSFM_KERNEL(compact_scan) {
  OBSFM_SHARED_CL(uint scratch[OBSFM_GROUP_SIZE])
  const int t = OBSFM_LOCAL_ID;
  const int chunk = (p.blocks + OBSFM_GROUP_SIZE - 1) / OBSFM_GROUP_SIZE;
  const int begin = t * chunk;
  const int end = begin + chunk < p.blocks ? begin + chunk : p.blocks;
  uint sum = 0u;
  for (int k = begin; k < end; ++k) sum += sums[k];
  scratch[t] = sum;
  OBSFM_BARRIER();
  if (t == 0) {
    uint running = 0u;
    for (int k = 0; k < OBSFM_GROUP_SIZE; ++k) {
      const uint v = scratch[k];
      scratch[k] = running;
      running += v;
    }
    total[0] = running;
  }
  OBSFM_BARRIER();
  uint running = scratch[t];
  for (int k = begin; k < end; ++k) {
    const uint v = sums[k];
    sums[k] = running;
    running += v;
  }
}
#endif

#define compact_write_BUFFERS(B) \
  B(0, R, uint, counts) B(1, R, uint, sums) B(2, W, uint, items)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_compact_write)
OBSFM_SHARED_GLSL(uint scratch[OBSFM_GROUP_SIZE])
OBSFM_KERNEL(compact_write) {
  OBSFM_SHARED_CL(uint scratch[OBSFM_GROUP_SIZE])
  OBSFM_COMPACT_ITEM_SUM
  if (t == 0) {
    uint running =
        OBSFM_GROUP_ID * OBSFM_COMPACT_BLOCK < p.n ? sums[OBSFM_GROUP_ID] : 0u;
    for (int k = 0; k < OBSFM_GROUP_SIZE; ++k) {
      const uint v = scratch[k];
      scratch[k] = running;
      running += v;
    }
  }
  OBSFM_BARRIER();
  uint next = scratch[t];
  for (int k = 0; k < OBSFM_COMPACT_PER_ITEM; ++k) {
    const int i = first + k;
    const uint c = i < p.n ? counts[i] : 0u;
    for (uint j = 0u; j < c; ++j) {
      items[next] = OBSFM_UINT(i) * 4u + j;
      next += 1u;
    }
  }
}
#endif

#endif  // OBSFM_COMPACT_KERNELS_H_
