// The SIFT kernels, one body each for GLSL and OpenCL (obsfm_kernel.h),
// following VLFeat 0.9.21 (vl/sift.c) step by step; the numerics are in
// sift_numerics.h. An octave tile's buffers: gauss (6 levels s = -1..4 of
// `pixels` floats), dog (5 levels), grad (levels s = 0..2, magnitude and
// angle interleaved), as VLFeat lays them out.
#ifndef OBSFM_SIFT_KERNELS_H_
#define OBSFM_SIFT_KERNELS_H_

#include "obsfm_kernel.h"
#include "sift_numerics.h"
#include "sift_params.h"

// Work-item i over `levels` planes of width x height from the plane after
// the first (DoG level l + 1, Gaussian level s + 1): its x, y and the index
// c of its pixel in that plane; items past the planes return.
#define OBSFM_PLANE_ITEM(levels)          \
  const int plane = p.width * p.height;   \
  const int i = OBSFM_ITEM;               \
  if (i >= plane * (levels)) return;      \
  const int x = i % p.width;              \
  const int y = (i / p.width) % p.height; \
  const int c = i + plane;

// A refined keypoint's record r (sift_refine): pixel (ix, iy), level, the
// offsets kept apart from the pixel (so offsets from it are exact), sigma,
// and VLFeat's rounded position (xi, yi) = (int)(x + 0.5).
#define OBSFM_SIFT_KEYPOINT(r)                   \
  const int ix = OBSFM_INT(records[r]);          \
  const int iy = OBSFM_INT(records[(r) + 1]);    \
  const int level = OBSFM_INT(records[(r) + 2]); \
  const float bx = records[(r) + 3];             \
  const float by = records[(r) + 4];             \
  const float sigma = records[(r) + 6];          \
  OBSFM_PRECISE float xf = OBSFM_FLOAT(ix) + bx; \
  OBSFM_PRECISE float yf = OBSFM_FLOAT(iy) + by; \
  const int xi = OBSFM_INT(xf + 0.5f);           \
  const int yi = OBSFM_INT(yf + 0.5f);

#define sift_ingest_BUFFERS(B) \
  B(0, R, uint, image) B(1, R, float, lut) B(2, W, float, dst)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_sift_ingest)
OBSFM_KERNEL(sift_ingest) {
  const int scale = p.upsample != 0 ? 2 : 1;
  const int out_width = p.in_width * scale;
  const int i = OBSFM_ITEM;
  if (i >= out_width * p.in_height * scale) return;
  const int X = i % out_width;
  const int Y = i / out_width;
  // Source pixels: (x, y) and, for odd X / Y, the next one (clamped: the
  // last row and column repeat, as VLFeat's upsampling does).
  const int x = X / scale;
  const int y = Y / scale;
  const int xn = (X % scale) == 1 && x + 1 < p.in_width ? x + 1 : x;
  const int yn = (Y % scale) == 1 && y + 1 < p.in_height ? y + 1 : y;
  float v[4];
  for (int k = 0; k < 4; ++k) {
    const int px = p.x0 + ((k & 1) != 0 ? xn : x);
    const int py = p.y0 + ((k & 2) != 0 ? yn : y);
    const int byte_index = py * p.image_width + px;
    const uint word = image[byte_index / 4];
    v[k] = lut[(word >> OBSFM_UINT(8 * (byte_index % 4))) & 255u];
  }
  // Rows first, then columns (VLFeat upsamples rows and transposes twice);
  // an even X (or Y) takes the pixel itself.
  OBSFM_PRECISE float top =
      (X % scale) == 1 && xn != x ? 0.5f * (v[0] + v[1]) : v[0];
  OBSFM_PRECISE float bottom =
      (X % scale) == 1 && xn != x ? 0.5f * (v[2] + v[3]) : v[2];
  OBSFM_PRECISE float value =
      (Y % scale) == 1 && yn != y ? 0.5f * (top + bottom) : top;
  dst[p.dst_offset + i] = value;
}
#endif

#define sift_crop_BUFFERS(B) B(0, R, float, src) B(1, W, float, dst)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_sift_crop)
OBSFM_KERNEL(sift_crop) {
  const int i = OBSFM_ITEM;
  if (i >= p.width * p.height) return;
  dst[i] = src[(p.y0 + i / p.width) * p.src_width + p.x0 + i % p.width];
}
#endif

#define sift_blur_BUFFERS(B) \
  B(0, R, float, src) B(1, W, float, dst) B(2, R, float, weights)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_sift_blur)
// Four columns of a source row r (clamped to the plane, VLFeat's border
// pixel repeated; lanes past the right edge read the last column). OpenCL:
// one vector load inside the plane. GLSL loads floats one by one anyway,
// so always the clamped columns: one path, which CPU drivers running
// invocations as SIMD lanes would otherwise take both sides of.
#define OBSFM_BLUR_CLAMPED_ROW(r)                                   \
  OBSFM_MAKE_FLOAT4(src[base + OBSFM_BLUR_CLAMP(r) * p.width + x0], \
                    src[base + OBSFM_BLUR_CLAMP(r) * p.width + xb], \
                    src[base + OBSFM_BLUR_CLAMP(r) * p.width + xc], \
                    src[base + OBSFM_BLUR_CLAMP(r) * p.width + xd])
#if defined(OBSFM_GLSL)
#define OBSFM_BLUR_ROW(r) OBSFM_BLUR_CLAMPED_ROW(r)
#else
#define OBSFM_BLUR_ROW(r)                                            \
  (x0 + 3 < p.width                                                  \
       ? OBSFM_LOAD4(src, base + OBSFM_BLUR_CLAMP(r) * p.width + x0) \
       : OBSFM_BLUR_CLAMPED_ROW(r))
#endif
#define OBSFM_BLUR_CLAMP(r) \
  ((r) < 0 ? 0 : ((r) > p.height - 1 ? p.height - 1 : (r)))
// Output column x0 + c (lane `lane` of the four accumulators), transposed:
// rows y0 .. y0 + 3 of the source are consecutive in dst.
#define OBSFM_BLUR_STORE(c, lane)                                          \
  if (x0 + (c) < p.width) {                                                \
    const int at = p.dst_offset + (x0 + (c)) * p.height + y0;              \
    if (y0 + 3 < p.height) {                                               \
      OBSFM_STORE4(dst, at,                                                \
                   OBSFM_MAKE_FLOAT4(a0.lane, a1.lane, a2.lane, a3.lane)); \
    } else {                                                               \
      dst[at] = a0.lane;                                                   \
      if (y0 + 1 < p.height) dst[at + 1] = a1.lane;                        \
      if (y0 + 2 < p.height) dst[at + 2] = a2.lane;                        \
    }                                                                      \
  }
// VLFeat's vl_imconvcol_vf: the columns of a width x height plane
// convolved with weights[0 .. 2 radius], written transposed (height wide),
// so that two passes blur columns and then rows as VLFeat's imsmooth does.
// A work-item makes 4 x 4 outputs: four columns as one vector, four rows
// from a window of four source rows sliding down the taps, so each source
// row is read once per item and not once per tap. Every output sums its
// taps from -radius to +radius in order, as the CPU path does.
OBSFM_KERNEL(sift_blur) {
  const int blocks_x = (p.width + 3) / 4;
  const int i = OBSFM_ITEM;
  if (i >= blocks_x * ((p.height + 3) / 4)) return;
  const int x0 = 4 * (i % blocks_x);
  const int y0 = 4 * (i / blocks_x);
  const int r = p.radius;
  const int base = p.src_offset;
  const int last_x = p.width - 1;
  const int xb = x0 + 1 < last_x ? x0 + 1 : last_x;
  const int xc = x0 + 2 < last_x ? x0 + 2 : last_x;
  const int xd = x0 + 3 < last_x ? x0 + 3 : last_x;
  OBSFM_PRECISE OBSFM_FLOAT4 a0 = OBSFM_FLOAT4_ZERO;
  OBSFM_PRECISE OBSFM_FLOAT4 a1 = OBSFM_FLOAT4_ZERO;
  OBSFM_PRECISE OBSFM_FLOAT4 a2 = OBSFM_FLOAT4_ZERO;
  OBSFM_PRECISE OBSFM_FLOAT4 a3 = OBSFM_FLOAT4_ZERO;
  OBSFM_FLOAT4 v0 = OBSFM_BLUR_ROW(y0 - r);
  OBSFM_FLOAT4 v1 = OBSFM_BLUR_ROW(y0 - r + 1);
  OBSFM_FLOAT4 v2 = OBSFM_BLUR_ROW(y0 - r + 2);
  for (int k = -r; k <= r; ++k) {
    const OBSFM_FLOAT4 v3 = OBSFM_BLUR_ROW(y0 + k + 3);
    const float w = weights[r - k];
    OBSFM_PRECISE OBSFM_FLOAT4 t0 = v0 * w;
    OBSFM_PRECISE OBSFM_FLOAT4 t1 = v1 * w;
    OBSFM_PRECISE OBSFM_FLOAT4 t2 = v2 * w;
    OBSFM_PRECISE OBSFM_FLOAT4 t3 = v3 * w;
    a0 = a0 + t0;
    a1 = a1 + t1;
    a2 = a2 + t2;
    a3 = a3 + t3;
    v0 = v1;
    v1 = v2;
    v2 = v3;
  }
  OBSFM_BLUR_STORE(0, x)
  OBSFM_BLUR_STORE(1, y)
  OBSFM_BLUR_STORE(2, z)
  OBSFM_BLUR_STORE(3, w)
}
#undef OBSFM_BLUR_ROW
#undef OBSFM_BLUR_CLAMPED_ROW
#undef OBSFM_BLUR_CLAMP
#undef OBSFM_BLUR_STORE
#endif

#define sift_dog_BUFFERS(B) B(0, R, float, gauss) B(1, W, float, dog)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_sift_dog)
OBSFM_KERNEL(sift_dog) {
  const int i = OBSFM_ITEM;
  if (i >= p.pixels * p.levels) return;
  OBSFM_PRECISE float d = gauss[i + p.pixels] - gauss[i];
  dog[i] = d;
}
#endif

#define sift_extrema_BUFFERS(B) B(0, R, float, dog) B(1, W, uint, flags)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_sift_extrema)
OBSFM_KERNEL(sift_extrema) {
  OBSFM_PLANE_ITEM(p.levels)  // c: DoG level l + 1
  uint flag = 0u;
  if (x >= 1 && x < p.width - 1 && y >= 1 && y < p.height - 1) {
    const float v = dog[c];
    bool is_max = v >= p.threshold;
    bool is_min = v <= -p.threshold;
    for (int ds = -1; ds <= 1 && (is_max || is_min); ++ds) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (ds == 0 && dy == 0 && dx == 0) continue;
          const float n = dog[c + ds * plane + dy * p.width + dx];
          is_max = is_max && v > n;
          is_min = is_min && v < n;
        }
      }
    }
    flag = is_max || is_min ? 1u : 0u;
  }
  flags[i] = flag;
}
#endif

#define sift_refine_BUFFERS(B) \
  B(0, R, float, dog)          \
  B(1, R, uint, candidates) B(2, W, float, records) B(3, W, uint, keep)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_sift_refine)
OBSFM_KERNEL(sift_refine) {
  const int i = OBSFM_ITEM;
  if (i >= p.count) return;
  const int plane = p.width * p.height;
  const int flag = OBSFM_INT(candidates[i] / 4u);
  int x = flag % p.width;
  int y = (flag / p.width) % p.height;
  const int level = flag / plane;  // DoG level - 1 = VLFeat's s (s_min -1)
  int dx = 0;
  int dy = 0;
  float c[27];
  float g[9];
  float b[3];
  // VLFeat: up to 5 Newton steps, moving a pixel while an offset > 0.6.
  for (int iter = 0; iter < 5; ++iter) {
    x += dx;
    y += dy;
    const int center = (level + 1) * plane + y * p.width + x;
    for (int k = 0; k < 27; ++k) {
      c[k] = dog[center + (k / 9 - 1) * plane + ((k / 3) % 3 - 1) * p.width +
                 k % 3 - 1];
    }
    obsfm_sift_refine_step(c, g, b);
    dx = (b[0] > 0.6f && x < p.width - 2 ? 1 : 0) +
         (b[0] < -0.6f && x > 1 ? -1 : 0);
    dy = (b[1] > 0.6f && y < p.height - 2 ? 1 : 0) +
         (b[1] < -0.6f && y > 1 ? -1 : 0);
    if (dx == 0 && dy == 0) break;
  }
  OBSFM_PRECISE float xn = OBSFM_FLOAT(x) + b[0];
  OBSFM_PRECISE float yn = OBSFM_FLOAT(y) + b[1];
  const bool core =
      xn >= p.core_x0 && xn < p.core_x1 && yn >= p.core_y0 && yn < p.core_y1;
  const bool good =
      obsfm_sift_keep(g, b, c[13], x, y, level, p.width, p.height, -1,
                      p.levels + 1, p.peak_threshold, p.edge_threshold);
  OBSFM_PRECISE float sn = OBSFM_FLOAT(level) + b[2];
  sn = sn / p.octave_resolution;
  OBSFM_PRECISE float sigma = p.sigma0 * obsfm_exp2(sn);
  const int r = i * OBSFM_SIFT_RECORD;
  records[r + 0] = OBSFM_FLOAT(x);
  records[r + 1] = OBSFM_FLOAT(y);
  records[r + 2] = OBSFM_FLOAT(level);
  records[r + 3] = b[0];
  records[r + 4] = b[1];
  records[r + 5] = b[2];
  records[r + 6] = sigma;
  records[r + 7] = 0.0f;
  keep[i] = good && core ? 1u : 0u;
}
#endif

#define sift_gradient_BUFFERS(B) B(0, R, float, gauss) B(1, W, float, grad)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_sift_gradient)
OBSFM_KERNEL(sift_gradient) {
  OBSFM_PLANE_ITEM(p.levels)  // c: Gaussian level s + 1 (s_min = -1)
  // VLFeat's update_gradient: central differences, one-sided on borders.
  const int xl = x > 0 ? c - 1 : c;
  const int xr = x < p.width - 1 ? c + 1 : c;
  const int yu = y > 0 ? c - p.width : c;
  const int yd = y < p.height - 1 ? c + p.width : c;
  OBSFM_PRECISE float gx = gauss[xr] - gauss[xl];
  OBSFM_PRECISE float gy = gauss[yd] - gauss[yu];
  if (x > 0 && x < p.width - 1) gx = 0.5f * gx;
  if (y > 0 && y < p.height - 1) gy = 0.5f * gy;
  OBSFM_PRECISE float gx2 = gx * gx;
  OBSFM_PRECISE float gy2 = gy * gy;
  OBSFM_PRECISE float sum = gx2 + gy2;
  grad[2 * i] = obsfm_fast_sqrt(sum);
  grad[2 * i + 1] = obsfm_sift_gradient_angle(gy, gx);
}
#endif

// clang-format off
#define sift_orientation_BUFFERS(B) \
  B(0, R, float, grad) \
  B(1, R, float, records) \
  B(2, R, uint, kept) \
  B(3, W, float, angles) \
  B(4, W, uint, counts) \
  B(5, R, float, expn)
// clang-format on
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_sift_orientation)
OBSFM_KERNEL(sift_orientation) {
  const int i = OBSFM_ITEM;
  if (i >= p.count) return;
  const int r = OBSFM_INT(kept[i] / 4u) * OBSFM_SIFT_RECORD;
  for (int k = 0; k < 4; ++k) angles[4 * i + k] = 0.0f;
  if (p.upright != 0) {
    counts[i] = 1u;
    return;
  }
  // VLFeat's vl_sift_calc_keypoint_orientations.
  OBSFM_SIFT_KEYPOINT(r)
  OBSFM_PRECISE float sigmaw = 1.5f * sigma;
  OBSFM_PRECISE float w3 = 3.0f * sigmaw;
  const int W = OBSFM_FLOOR(w3) > 1.0f ? OBSFM_INT(OBSFM_FLOOR(w3)) : 1;
  const int plane = p.width * p.height;
  float hist[36];
  for (int k = 0; k < 36; ++k) hist[k] = 0.0f;
  if (xi >= 0 && xi <= p.width - 1 && yi >= 0 && yi <= p.height - 1) {
    OBSFM_PRECISE float two_s2 = 2.0f * sigmaw;
    two_s2 = two_s2 * sigmaw;
    OBSFM_PRECISE float limit = OBSFM_FLOAT(W * W) + 0.6f;
    const int y0 = -W > -yi ? -W : -yi;
    const int y1 = W < p.height - 1 - yi ? W : p.height - 1 - yi;
    const int x0 = -W > -xi ? -W : -xi;
    const int x1 = W < p.width - 1 - xi ? W : p.width - 1 - xi;
    for (int ys = y0; ys <= y1; ++ys) {
      for (int xs = x0; xs <= x1; ++xs) {
        OBSFM_PRECISE float ddx = OBSFM_FLOAT(xi + xs - ix) - bx;
        OBSFM_PRECISE float ddy = OBSFM_FLOAT(yi + ys - iy) - by;
        OBSFM_PRECISE float r2 = ddx * ddx;
        OBSFM_PRECISE float r2y = ddy * ddy;
        r2 = r2 + r2y;
        if (r2 >= limit) continue;
        OBSFM_PRECISE float e = r2 / two_s2;
        OBSFM_PRECISE float wgt = OBSFM_FAST_EXPN(expn, e);
        const int g = 2 * (level * plane + (yi + ys) * p.width + xi + xs);
        OBSFM_PRECISE float fbin = 36.0f * grad[g + 1];
        fbin = fbin / (2.0f * OBSFM_SIFT_PI);
        // VLFeat's VL_SIFT_BILINEAR_ORIENTATIONS: two bins, linearly.
        const int bin = OBSFM_INT(OBSFM_FLOOR(fbin - 0.5f));
        OBSFM_PRECISE float rbin = fbin - OBSFM_FLOAT(bin);
        rbin = rbin - 0.5f;
        OBSFM_PRECISE float lower = (1.0f - rbin) * grad[g];
        lower = lower * wgt;
        OBSFM_PRECISE float upper = rbin * grad[g];
        upper = upper * wgt;
        hist[(bin + 36) % 36] = hist[(bin + 36) % 36] + lower;
        hist[(bin + 1) % 36] = hist[(bin + 1) % 36] + upper;
      }
    }
  }
  float found[4];
  const int n = obsfm_sift_orientation_peaks(hist, found);
  for (int k = 0; k < 4; ++k) angles[4 * i + k] = found[k];
  counts[i] = OBSFM_UINT(n < p.max_orientations ? n : p.max_orientations);
}
#endif

// Narrows span = [first, last] of a row's pixels dxi (offset ddx = dxi +
// dx0 from the keypoint) to those whose a ddx + b lies in [lo, hi), with a
// pixel of slack each side: the span only skips pixels that cannot pass
// the exact test that follows, so its own rounding decides nothing.
OBSFM_FN void obsfm_sift_narrow_row(float a, float b, float lo, float hi,
                                    float dx0, OBSFM_INOUT int span[2]) {
  if (OBSFM_FABS(a) < 1.0e-3f) {  // a ddx is below 0.1 px in the window
    if (b < lo - 1.0f || b > hi + 1.0f) span[1] = span[0] - 1;
    return;
  }
  float l = (lo - b) / a;
  float h = (hi - b) / a;
  if (l > h) {
    const float t = l;
    l = h;
    h = t;
  }
  const int first = OBSFM_INT(OBSFM_FLOOR(l - dx0)) - 1;
  const int last = OBSFM_INT(OBSFM_FLOOR(h - dx0)) + 2;
  span[0] = span[0] > first ? span[0] : first;
  span[1] = span[1] < last ? span[1] : last;
}

// clang-format off
#define sift_descriptor_BUFFERS(B) \
  B(0, R, float, grad) \
  B(1, R, float, records) \
  B(2, R, uint, kept) \
  B(3, R, float, angles) \
  B(4, R, uint, features) \
  B(5, W, float, raw) \
  B(6, R, float, expn)
// clang-format on
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_sift_descriptor)
// VLFeat's vl_sift_calc_keypoint_descriptor (magnif 3, 4 x 4 cells x 8
// orientations), one work-item a (feature, cell): each visits the window's
// pixels in raster order and keeps the contributions to its own cell, so
// every bin sums the same terms in the same order as VLFeat's loop, with no
// per-item array (which CPU drivers spill).
OBSFM_KERNEL(sift_descriptor) {
  const int item = OBSFM_ITEM;
  if (item >= p.count * 16) return;
  const int i = item / 16;
  const int cell_x = (item % 16) % 4 - 2;  // VLFeat's binx of the cell
  const int cell_y = (item % 16) / 4 - 2;
  const int k_index = OBSFM_INT(features[i] / 4u);
  const int o = OBSFM_INT(features[i] % 4u);
  const int r = OBSFM_INT(kept[k_index] / 4u) * OBSFM_SIFT_RECORD;
  OBSFM_SIFT_KEYPOINT(r)
  const float angle0 = angles[4 * k_index + o];
  OBSFM_PRECISE float st0 = obsfm_sin_or_cos(angle0, false);
  OBSFM_PRECISE float ct0 = obsfm_sin_or_cos(angle0, true);
  OBSFM_PRECISE float SBP = 3.0f * sigma;
  OBSFM_PRECISE float wr = 1.41421356f * SBP;
  wr = wr * 5.0f;
  wr = wr / 2.0f;
  const int W = OBSFM_INT(OBSFM_FLOOR(wr + 0.5f));
  const int plane = p.width * p.height;
  OBSFM_PRECISE float h0 = 0.0f;
  OBSFM_PRECISE float h1 = 0.0f;
  OBSFM_PRECISE float h2 = 0.0f;
  OBSFM_PRECISE float h3 = 0.0f;
  OBSFM_PRECISE float h4 = 0.0f;
  OBSFM_PRECISE float h5 = 0.0f;
  OBSFM_PRECISE float h6 = 0.0f;
  OBSFM_PRECISE float h7 = 0.0f;
  if (xi >= 0 && xi < p.width && yi >= 0 && yi < p.height - 1) {
    // Only pixels within the rotated square of the cell's 2 x 2 bins (nx
    // in [cell_x - 0.5, cell_x + 1.5), the same for ny) can reach it: its
    // rows' bounding box, and in each row the span that
    // obsfm_sift_narrow_row finds, with 1 px of slack, as membership is
    // decided exactly below.
    const float ccx = OBSFM_FLOAT(cell_x) + 0.5f;
    const float ccy = OBSFM_FLOAT(cell_y) + 0.5f;
    const float cy = (st0 * ccx + ct0 * ccy) * SBP;
    const float extent = (OBSFM_FABS(ct0) + OBSFM_FABS(st0)) * SBP + 1.0f;
    const int by0 = OBSFM_INT(OBSFM_FLOOR(cy - extent));
    const int by1 = OBSFM_INT(OBSFM_FLOOR(cy + extent)) + 1;
    int y0 = -W > 1 - yi ? -W : 1 - yi;
    int y1 = W < p.height - yi - 2 ? W : p.height - yi - 2;
    const int x0 = -W > 1 - xi ? -W : 1 - xi;
    const int x1 = W < p.width - xi - 2 ? W : p.width - xi - 2;
    y0 = y0 > by0 ? y0 : by0;
    y1 = y1 < by1 ? y1 : by1;
    const float dx0 = OBSFM_FLOAT(xi - ix) - bx;  // ddx = dxi + dx0
    const float nx_lo = (OBSFM_FLOAT(cell_x) - 0.5f) * SBP;
    const float ny_lo = (OBSFM_FLOAT(cell_y) - 0.5f) * SBP;
    for (int dyi = y0; dyi <= y1; ++dyi) {
      const float row_dy = OBSFM_FLOAT(yi + dyi - iy) - by;
      int span[2];
      span[0] = x0;
      span[1] = x1;
      obsfm_sift_narrow_row(ct0, st0 * row_dy, nx_lo, nx_lo + 2.0f * SBP, dx0,
                            span);
      obsfm_sift_narrow_row(-st0, ct0 * row_dy, ny_lo, ny_lo + 2.0f * SBP, dx0,
                            span);
      for (int dxi = span[0]; dxi <= span[1]; ++dxi) {
        OBSFM_PRECISE float ddx = OBSFM_FLOAT(xi + dxi - ix) - bx;
        OBSFM_PRECISE float ddy = OBSFM_FLOAT(yi + dyi - iy) - by;
        OBSFM_PRECISE float t1 = ct0 * ddx;
        OBSFM_PRECISE float t2 = st0 * ddy;
        OBSFM_PRECISE float nx = t1 + t2;
        nx = nx / SBP;
        const int binx = OBSFM_INT(OBSFM_FLOOR(nx - 0.5f));
        // This cell takes dbinx = cell_x - binx (0 or 1), else nothing.
        const int dbinx = cell_x - binx;
        if (dbinx < 0 || dbinx > 1) continue;
        t1 = -st0 * ddx;
        t2 = ct0 * ddy;
        OBSFM_PRECISE float ny = t1 + t2;
        ny = ny / SBP;
        const int biny = OBSFM_INT(OBSFM_FLOOR(ny - 0.5f));
        const int dbiny = cell_y - biny;
        if (dbiny < 0 || dbiny > 1) continue;
        const int g = 2 * (level * plane + (yi + dyi) * p.width + xi + dxi);
        OBSFM_PRECISE float mod = grad[g];
        OBSFM_PRECISE float theta = obsfm_mod_2pi(grad[g + 1] - angle0);
        OBSFM_PRECISE float nt = 8.0f * theta;
        nt = nt / (2.0f * OBSFM_SIFT_PI);
        OBSFM_PRECISE float r2 = nx * nx;
        t1 = ny * ny;
        r2 = r2 + t1;
        OBSFM_PRECISE float e = r2 / 8.0f;
        OBSFM_PRECISE float win = OBSFM_FAST_EXPN(expn, e);
        const int bint = OBSFM_INT(OBSFM_FLOOR(nt));
        OBSFM_PRECISE float rbinx = nx - (OBSFM_FLOAT(binx) + 0.5f);
        OBSFM_PRECISE float rbiny = ny - (OBSFM_FLOAT(biny) + 0.5f);
        OBSFM_PRECISE float rbint = nt - OBSFM_FLOAT(bint);
        OBSFM_PRECISE float wxy = win * mod;
        wxy = wxy * OBSFM_FABS(OBSFM_FLOAT(1 - dbinx) - rbinx);
        wxy = wxy * OBSFM_FABS(OBSFM_FLOAT(1 - dbiny) - rbiny);
        OBSFM_PRECISE float w0 = wxy * OBSFM_FABS(1.0f - rbint);
        OBSFM_PRECISE float w1 = wxy * OBSFM_FABS(-rbint);
        const int t0 = bint % 8;
        const int tn = (bint + 1) % 8;
        // Selects instead of an indexed array; adding 0 leaves a bin as is.
        h0 = h0 + (t0 == 0 ? w0 : (tn == 0 ? w1 : 0.0f));
        h1 = h1 + (t0 == 1 ? w0 : (tn == 1 ? w1 : 0.0f));
        h2 = h2 + (t0 == 2 ? w0 : (tn == 2 ? w1 : 0.0f));
        h3 = h3 + (t0 == 3 ? w0 : (tn == 3 ? w1 : 0.0f));
        h4 = h4 + (t0 == 4 ? w0 : (tn == 4 ? w1 : 0.0f));
        h5 = h5 + (t0 == 5 ? w0 : (tn == 5 ? w1 : 0.0f));
        h6 = h6 + (t0 == 6 ? w0 : (tn == 6 ? w1 : 0.0f));
        h7 = h7 + (t0 == 7 ? w0 : (tn == 7 ? w1 : 0.0f));
      }
    }
  }
  const int at = 128 * i + (cell_y + 2) * 32 + (cell_x + 2) * 8;
  raw[at + 0] = h0;
  raw[at + 1] = h1;
  raw[at + 2] = h2;
  raw[at + 3] = h3;
  raw[at + 4] = h4;
  raw[at + 5] = h5;
  raw[at + 6] = h6;
  raw[at + 7] = h7;
}
#endif

#define sift_finish_BUFFERS(B) B(0, R, float, raw) B(1, W, uint, descriptors)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_sift_finish)
// A raw descriptor to COLMAP's bytes: VLFeat's normalise, clamp at 0.2,
// normalise, then COLMAP's quantiser, as the CPU path runs them.
OBSFM_KERNEL(sift_finish) {
  const int i = OBSFM_ITEM;
  if (i >= p.count) return;
  float d[128];
  for (int k = 0; k < 128; ++k) d[k] = raw[128 * i + k];
  obsfm_sift_finish_descriptor(d);
  uint words[32];
  obsfm_sift_quantize(d, p.root_sift != 0, words);
  for (int w = 0; w < 32; ++w) descriptors[32 * i + w] = words[w];
}
#endif

#define sift_downsample_BUFFERS(B) B(0, R, float, gauss) B(1, W, float, base)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_sift_downsample)
OBSFM_KERNEL(sift_downsample) {
  const int w = p.x_end - p.x_begin;
  const int i = OBSFM_ITEM;
  if (i >= w * (p.y_end - p.y_begin)) return;
  const int x = p.x_begin + i % w;
  const int y = p.y_begin + i / w;
  base[y * p.base_width + x] =
      gauss[p.level_offset + (2 * y - p.ry0) * p.tile_width + 2 * x - p.rx0];
}
#endif

#define sift_probe_BUFFERS(B) \
  B(0, R, float, in_values) B(1, W, float, out_values) B(2, R, float, expn)
#if defined(OBSFM_OPENCL) || defined(OBSFM_ONLY_sift_probe)
OBSFM_KERNEL(sift_probe) {
  const int i = OBSFM_ITEM;
  if (i >= p.count) return;
  if (p.function == 0) {
    out_values[i] = obsfm_fast_atan2(in_values[2 * i], in_values[2 * i + 1]);
  } else if (p.function == 1) {
    out_values[i] = obsfm_fast_sqrt(in_values[i]);
  } else if (p.function == 2) {
    out_values[i] = OBSFM_FAST_EXPN(expn, in_values[i]);
  } else if (p.function == 3 || p.function == 4) {
    out_values[i] = obsfm_sin_or_cos(in_values[i], p.function == 4);
  } else if (p.function == 7) {
    out_values[i] = obsfm_exp2(in_values[i]);
  } else if (p.function == 5) {
    out_values[i] =
        obsfm_sift_gradient_angle(in_values[2 * i], in_values[2 * i + 1]);
  } else if (p.function == 8) {
    // The device's fp32 multiply-add rate: eight chains of four-lane fma,
    // in_values[0] steps each (64 flops a step and item).
    const float b = in_values[1];
    const OBSFM_FLOAT4 c = OBSFM_MAKE_FLOAT4(b, b, b, b);
    OBSFM_FLOAT4 a0 = c * OBSFM_FLOAT(i);
    OBSFM_FLOAT4 a1 = a0 + c;
    OBSFM_FLOAT4 a2 = a1 + c;
    OBSFM_FLOAT4 a3 = a2 + c;
    OBSFM_FLOAT4 a4 = a3 + c;
    OBSFM_FLOAT4 a5 = a4 + c;
    OBSFM_FLOAT4 a6 = a5 + c;
    OBSFM_FLOAT4 a7 = a6 + c;
    const int steps = OBSFM_INT(in_values[0]);
    for (int k = 0; k < steps; ++k) {
      a0 = fma(a0, c, c);
      a1 = fma(a1, c, c);
      a2 = fma(a2, c, c);
      a3 = fma(a3, c, c);
      a4 = fma(a4, c, c);
      a5 = fma(a5, c, c);
      a6 = fma(a6, c, c);
      a7 = fma(a7, c, c);
    }
    const OBSFM_FLOAT4 s = ((a0 + a1) + (a2 + a3)) + ((a4 + a5) + (a6 + a7));
    out_values[i] = (s.x + s.y) + (s.z + s.w);
  } else if (p.function == 9) {
    // The device's copy bandwidth: four floats an item.
    OBSFM_STORE4(out_values, 4 * i, OBSFM_LOAD4(in_values, 4 * i));
  } else {
    float hist[36];
    for (int k = 0; k < 36; ++k) hist[k] = in_values[36 * i + k];
    float found[4];
    for (int k = 0; k < 4; ++k) found[k] = 0.0f;
    const int n = obsfm_sift_orientation_peaks(hist, found);
    for (int k = 0; k < 4; ++k) out_values[5 * i + k] = found[k];
    out_values[5 * i + 4] = OBSFM_FLOAT(n);
  }
}
#endif

#endif  // OBSFM_SIFT_KERNELS_H_
