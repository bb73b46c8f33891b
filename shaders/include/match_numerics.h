// The epipolar predicate of guided matching, one source for the CPU matcher
// (C++), the Vulkan shader and the OpenCL kernel (obsfm_dialect.h), so that
// every backend masks the same candidates: products and sums only, no
// fused multiply-add (OBSFM_PRECISE), no square root or division, whose
// rounding the backends do not share.
#ifndef OBSFM_MATCH_NUMERICS_H_
#define OBSFM_MATCH_NUMERICS_H_

#include "obsfm_dialect.h"

// One component of the epipolar line E (x, y, 1) of a normalised point of
// the first image: row (e_a, e_b, e_c) of E.
OBSFM_FN float obsfm_epipolar_line(float e_a, float e_b, float e_c, float x,
                                   float y) {
  OBSFM_PRECISE float u = e_a * x;
  OBSFM_PRECISE float v = e_b * y;
  OBSFM_PRECISE float s = u + v + e_c;
  return s;
}

// 1 when the normalised point (x, y) of the second image lies farther than
// max_distance (given squared) from the line (l0, l1, l2): (l . x)^2 >
// max_distance^2 (l0^2 + l1^2). A degenerate line (l0 = l1 = 0) bounds
// nothing.
OBSFM_FN int obsfm_outside_band(float l0, float l1, float l2, float x, float y,
                                float max_distance_sq) {
  OBSFM_PRECISE float a = l0 * x;
  OBSFM_PRECISE float b = l1 * y;
  OBSFM_PRECISE float d = a + b + l2;
  OBSFM_PRECISE float l0_sq = l0 * l0;
  OBSFM_PRECISE float l1_sq = l1 * l1;
  OBSFM_PRECISE float n = l0_sq + l1_sq;
  OBSFM_PRECISE float lhs = d * d;
  OBSFM_PRECISE float rhs = max_distance_sq * n;
  return (n > 0.0f && lhs > rhs) ? 1 : 0;
}

#endif  // OBSFM_MATCH_NUMERICS_H_
