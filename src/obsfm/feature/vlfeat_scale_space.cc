// The Gaussian scale space, the DoG, its extrema and their refinement, and
// the gradients of vl/sift.c (feature/vlfeat_dense.h), vectorised.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "obsfm/compute/image_ops.h"
#include "obsfm/feature/vlfeat_dense.h"
#include "obsfm/feature/vlfeat_numerics.h"

namespace obsfm {
namespace {

using namespace vlfeat;  // NOLINT: VLFeat's numerics, named as in vl/

// -------------------------------------------------------- scale space

// out[x] = sum over t = 0 .. taps - 1 of rows[t][x] * filter[taps - 1 - t],
// in that order: vl_imconvcol_vf's taps -r .. r with weights[r - k].
OBSFM_DISPATCH void FilterRows(const float* const* rows, const float* filter,
                               int taps, int width, float* out) {
  int x = 0;
  for (; x + 64 <= width; x += 64) {  // four independent sums a tap
    Float16 a0 = {}, a1 = {}, a2 = {}, a3 = {};
    for (int t = 0; t < taps; ++t) {
      const Float16* in = reinterpret_cast<const Float16*>(rows[t] + x);
      const float g = filter[taps - 1 - t];
      a0 = a0 + in[0] * g;
      a1 = a1 + in[1] * g;
      a2 = a2 + in[2] * g;
      a3 = a3 + in[3] * g;
    }
    Float16* o = reinterpret_cast<Float16*>(out + x);
    o[0] = a0;
    o[1] = a1;
    o[2] = a2;
    o[3] = a3;
  }
  for (; x + 16 <= width; x += 16) {
    Float16 a = {};
    for (int t = 0; t < taps; ++t) {
      a = a +
          *reinterpret_cast<const Float16*>(rows[t] + x) * filter[taps - 1 - t];
    }
    *reinterpret_cast<Float16*>(out + x) = a;
  }
  for (; x < width; ++x) {
    float acc = 0;
    for (int t = 0; t < taps; ++t) {
      acc = acc + rows[t][x] * filter[taps - 1 - t];
    }
    out[x] = acc;
  }
}

// _vl_sift_smooth: columns, then rows, borders repeated, a row at a time
// (each row's column pass into a padded buffer, then its row pass).
void Smooth(float* out, float* temp, const float* in, int width, int height,
            double sigma) {
  const std::vector<float> filter = GaussianKernel(sigma);
  const int taps = static_cast<int>(filter.size());
  const int r = taps / 2;
  const float* src = in;
  if (in == out) {
    std::memcpy(temp, in, sizeof(float) * width * height);
    src = temp;
  }
  std::vector<float> padded(width + 2 * r);
  std::vector<const float*> columns(taps), shifted(taps);
  for (int t = 0; t < taps; ++t) shifted[t] = padded.data() + t;
  for (int y = 0; y < height; ++y) {
    for (int t = 0; t < taps; ++t) {
      columns[t] =
          src +
          static_cast<size_t>(std::clamp(y + t - r, 0, height - 1)) * width;
    }
    float* row = padded.data() + r;
    FilterRows(columns.data(), filter.data(), taps, width, row);
    std::fill(padded.begin(), padded.begin() + r, row[0]);
    std::fill(padded.begin() + r + width, padded.end(), row[width - 1]);
    FilterRows(shifted.data(), filter.data(), taps, width,
               out + static_cast<size_t>(y) * width);
  }
}

inline float Half(float a, float b) {  // `0.5 * (a + b)` into a float
  return static_cast<float>(0.5 * (a + b));
}

OBSFM_DISPATCH void UpsampleRow(const float* in, int width, float* out) {
  for (int x = 0; x < width - 1; ++x) {
    out[2 * x] = in[x];
    out[2 * x + 1] = Half(in[x], in[x + 1]);
  }
  out[2 * width - 2] = in[width - 1];
  out[2 * width - 1] = in[width - 1];
}

OBSFM_DISPATCH void MeanRow(const float* a, const float* b, int width,
                            float* out) {
  for (int x = 0; x < width; ++x) out[x] = Half(a[x], b[x]);
}

// copy_and_upsample_rows twice (rows, then columns, each transposed):
// 2 width x 2 height pixels, the last row and column repeated.
void Upsample(const float* in, int width, int height, float* out) {
  const int w2 = 2 * width;
  for (int y = 0; y < height; ++y) {
    UpsampleRow(in + static_cast<size_t>(y) * width, width,
                out + static_cast<size_t>(2 * y) * w2);
  }
  for (int y = 0; y < height - 1; ++y) {
    MeanRow(out + static_cast<size_t>(2 * y) * w2,
            out + static_cast<size_t>(2 * y + 2) * w2, w2,
            out + static_cast<size_t>(2 * y + 1) * w2);
  }
  std::memcpy(out + static_cast<size_t>(2 * height - 1) * w2,
              out + static_cast<size_t>(2 * height - 2) * w2,
              sizeof(float) * w2);
}

// copy_and_downsample by 2^d into width >> d x height >> d pixels.
void Downsample(const float* in, int width, int out_width, int out_height,
                int d, float* out) {
  const int step = 1 << d;
  for (int y = 0; y < out_height; ++y) {
    const float* row = in + static_cast<size_t>(y) * step * width;
    float* o = out + static_cast<size_t>(y) * out_width;
    for (int x = 0; x < out_width; ++x) o[x] = row[x * step];
  }
}

int ShiftLeft(int x, int n) { return n >= 0 ? x << n : x >> -n; }

float* Level(VlSiftFilt* f, int s) { return vl_sift_get_octave(f, s); }

void FillOctave(VlSiftFilt* f, int last_level) {
  const int w = f->octave_width, h = f->octave_height;
  for (int s = f->s_min + 1; s <= std::min(f->s_max, last_level); ++s) {
    const double sd = f->dsigma0 * std::pow(f->sigmak, s);
    Smooth(Level(f, s), f->temp, Level(f, s - 1), w, h, sd);
  }
}

// ---------------------------------------------------------- gradients

inline void SaveGradient(float gx, float gy, float* out) {
  out[0] = FastSqrt(gx * gx + gy * gy);
  // atan2's result lies within [-pi - 1e-6, pi + 1e-6] for every input,
  // so the sum with 2 pi needs at most one step of vl_mod_2pi_f.
  const float s = static_cast<float>(FastAtan2(gy, gx) + 2 * kPi);
  out[1] = s > kTwoPiF ? s - kTwoPiF : s;
}

// One row of update_gradient: `up` and `down` are the rows above and below
// (the row itself on the first and last rows, where gy is one-sided).
OBSFM_DISPATCH void GradientRow(const float* up, const float* mid,
                                const float* down, bool half_y, int width,
                                float* grad) {
  const float ky = half_y ? 0.5f : 1.0f;  // 0.5 * (float) is exact
  SaveGradient(mid[1] - mid[0], ky * (down[0] - up[0]), grad);
  for (int x = 1; x < width - 1; ++x) {
    const float gx = static_cast<float>(0.5 * (mid[x + 1] - mid[x - 1]));
    const float gy = ky * (down[x] - up[x]);
    SaveGradient(gx, gy, grad + 2 * x);
  }
  const int l = width - 1;
  SaveGradient(mid[l] - mid[l - 1], ky * (down[l] - up[l]), grad + 2 * l);
}

// ---------------------------------------------------------- detection

OBSFM_DISPATCH void Difference(const float* a, const float* b, size_t n,
                               float* out) {
  for (size_t i = 0; i < n; ++i) out[i] = b[i] - a[i];
}

// VLFeat's CHECK_NEIGHBORS for the pixels x = 1 .. width - 2 of a row:
// flags[x] = 1 where the DoG value is a strict maximum over its 26
// neighbours and >= 0.8 tp, or a strict minimum and <= -0.8 tp (the same
// comparisons; VLFeat stops at the first that fails). `above` is the
// least float >= 0.8 tp: for a float v, v >= 0.8 tp (in double) exactly
// when v >= above. The neighbours are written out so the loop vectorises.
OBSFM_DISPATCH void ExtremaRow(const float* const* row_pointers, int width,
                               float above, uint8_t* __restrict flags) {
  // Rows: levels s - 1, s, s + 1 x y - 1, y, y + 1 (copied: the byte
  // stores could alias the pointer array).
  const float* rows[9];
  for (int r = 0; r < 9; ++r) rows[r] = row_pointers[r];
  const float* c = rows[4];
  for (int x = 1; x < width - 1; ++x) {
    const float v = c[x];
    int is_max = v >= above, is_min = v <= -above;
#define OBSFM_NEIGHBOUR(r, dx)       \
  do {                               \
    const float n = rows[r][x + dx]; \
    is_max &= v > n;                 \
    is_min &= v < n;                 \
  } while (false)
#define OBSFM_NEIGHBOURS(r) \
  OBSFM_NEIGHBOUR(r, -1);   \
  OBSFM_NEIGHBOUR(r, 0);    \
  OBSFM_NEIGHBOUR(r, 1)
    OBSFM_NEIGHBOURS(0);
    OBSFM_NEIGHBOURS(1);
    OBSFM_NEIGHBOURS(2);
    OBSFM_NEIGHBOURS(3);
    OBSFM_NEIGHBOUR(4, -1);  // the row of the value itself
    OBSFM_NEIGHBOUR(4, 1);
    OBSFM_NEIGHBOURS(5);
    OBSFM_NEIGHBOURS(6);
    OBSFM_NEIGHBOURS(7);
    OBSFM_NEIGHBOURS(8);
#undef OBSFM_NEIGHBOURS
#undef OBSFM_NEIGHBOUR
    flags[x] = static_cast<uint8_t>(is_max | is_min);
  }
}

// One refinement of VLFeat's loop: the gradient and Hessian of the DoG at
// `pt`, and the offset b solving the 3 x 3 system by its Gauss elimination.
struct Refinement {
  double Dx, Dy, Ds, Dxx, Dyy, Dss, Dxy, Dxs, Dys;
  double b[3];
};

Refinement RefineAt(const float* pt, int yo, int so) {
  auto at = [&](int dx, int dy, int ds) { return pt[dx + dy * yo + ds * so]; };
  Refinement r;
  r.Dx = 0.5 * (at(+1, 0, 0) - at(-1, 0, 0));
  r.Dy = 0.5 * (at(0, +1, 0) - at(0, -1, 0));
  r.Ds = 0.5 * (at(0, 0, +1) - at(0, 0, -1));
  r.Dxx = (at(+1, 0, 0) + at(-1, 0, 0) - 2.0 * at(0, 0, 0));
  r.Dyy = (at(0, +1, 0) + at(0, -1, 0) - 2.0 * at(0, 0, 0));
  r.Dss = (at(0, 0, +1) + at(0, 0, -1) - 2.0 * at(0, 0, 0));
  r.Dxy =
      0.25 * (at(+1, +1, 0) + at(-1, -1, 0) - at(-1, +1, 0) - at(+1, -1, 0));
  r.Dxs =
      0.25 * (at(+1, 0, +1) + at(-1, 0, -1) - at(-1, 0, +1) - at(+1, 0, -1));
  r.Dys =
      0.25 * (at(0, +1, +1) + at(0, -1, -1) - at(0, -1, +1) - at(0, +1, -1));
  double A[9];  // Aat(i, j) = A[i + 3 j]
  A[0] = r.Dxx;
  A[4] = r.Dyy;
  A[8] = r.Dss;
  A[3] = A[1] = r.Dxy;
  A[6] = A[2] = r.Dxs;
  A[7] = A[5] = r.Dys;
  double* b = r.b;
  b[0] = -r.Dx;
  b[1] = -r.Dy;
  b[2] = -r.Ds;
  for (int j = 0; j < 3; ++j) {
    double maxa = 0, maxabsa = 0;
    int maxi = -1;
    for (int i = j; i < 3; ++i) {
      const double a = A[i + 3 * j];
      const double absa = std::fabs(a);
      if (absa > maxabsa) {
        maxa = a;
        maxabsa = absa;
        maxi = i;
      }
    }
    if (maxabsa < 1e-10f) {
      b[0] = b[1] = b[2] = 0;
      break;
    }
    const int i = maxi;
    for (int jj = j; jj < 3; ++jj) {
      std::swap(A[i + 3 * jj], A[j + 3 * jj]);
      A[j + 3 * jj] /= maxa;
    }
    std::swap(b[j], b[i]);
    b[j] /= maxa;
    for (int ii = j + 1; ii < 3; ++ii) {
      const double x = A[ii + 3 * j];
      for (int jj = j; jj < 3; ++jj) A[ii + 3 * jj] -= x * A[j + 3 * jj];
      b[ii] -= x * b[j];
    }
  }
  for (int i = 2; i > 0; --i) {
    const double x = b[i];
    for (int ii = i - 1; ii >= 0; --ii) b[ii] -= x * A[ii + 3 * i];
  }
  return r;
}

// VLFeat's refinement of the extremum k (ix, iy, is): true and k filled
// as VLFeat fills it when kept.
bool RefineKeypoint(const VlSiftFilt* f, VlSiftKeypoint* k) {
  const int w = f->octave_width, h = f->octave_height;
  const int yo = w, so = w * h;
  const double tp = f->peak_thresh, te = f->edge_thresh;
  int x = k->ix, y = k->iy;
  const int s = k->is;
  int dx = 0, dy = 0;
  const float* pt = nullptr;
  Refinement r{};
  for (int iter = 0; iter < 5; ++iter) {
    x += dx;
    y += dy;
    pt = f->dog + x + static_cast<size_t>(yo) * y +
         static_cast<size_t>(so) * (s - f->s_min);
    r = RefineAt(pt, yo, so);
    dx = ((r.b[0] > 0.6 && x < w - 2) ? 1 : 0) +
         ((r.b[0] < -0.6 && x > 1) ? -1 : 0);
    dy = ((r.b[1] > 0.6 && y < h - 2) ? 1 : 0) +
         ((r.b[1] < -0.6 && y > 1) ? -1 : 0);
    if (dx == 0 && dy == 0) break;
  }
  const double* b = r.b;
  const double val = pt[0] + 0.5 * (r.Dx * b[0] + r.Dy * b[1] + r.Ds * b[2]);
  const double score =
      (r.Dxx + r.Dyy) * (r.Dxx + r.Dyy) / (r.Dxx * r.Dyy - r.Dxy * r.Dxy);
  const double xn = x + b[0], yn = y + b[1], sn = s + b[2];
  const bool good = std::fabs(val) > tp && score < (te + 1) * (te + 1) / te &&
                    score >= 0 && std::fabs(b[0]) < 1.5 &&
                    std::fabs(b[1]) < 1.5 && std::fabs(b[2]) < 1.5 && xn >= 0 &&
                    xn <= w - 1 && yn >= 0 && yn <= h - 1 && sn >= f->s_min &&
                    sn <= f->s_max;
  if (!good) return false;
  const double xper = std::pow(2.0, f->o_cur);
  k->o = f->o_cur;
  k->ix = x;
  k->iy = y;
  k->is = s;
  k->s = static_cast<float>(sn);
  k->x = static_cast<float>(xn * xper);
  k->y = static_cast<float>(yn * xper);
  k->sigma = static_cast<float>(f->sigma0 * std::pow(2.0, sn / f->S) * xper);
  return true;
}

void AddCandidate(VlSiftFilt* f, int x, int y, int s) {
  if (f->nkeys >= f->keys_res) {
    f->keys_res += 500;
    f->keys = static_cast<VlSiftKeypoint*>(
        f->keys ? vl_realloc(f->keys, f->keys_res * sizeof(VlSiftKeypoint))
                : vl_malloc(f->keys_res * sizeof(VlSiftKeypoint)));
  }
  VlSiftKeypoint* k = f->keys + f->nkeys++;
  k->ix = x;
  k->iy = y;
  k->is = s;
}

}  // namespace

int ProcessFirstOctave(VlSiftFilt* f, const float* image, int last_level) {
  if (f->o_min < -1) return vl_sift_process_first_octave(f, image);
  f->o_cur = f->o_min;
  f->nkeys = 0;
  const int w = f->octave_width = ShiftLeft(f->width, -f->o_cur);
  const int h = f->octave_height = ShiftLeft(f->height, -f->o_cur);
  if (f->O == 0) return VL_ERR_EOF;
  float* octave = Level(f, f->s_min);
  if (f->o_min < 0) {
    Upsample(image, f->width, f->height, octave);
  } else if (f->o_min > 0) {
    Downsample(image, f->width, w, h, f->o_min, octave);
  } else {
    std::memcpy(octave, image, sizeof(float) * w * h);
  }
  const double sa = f->sigma0 * std::pow(f->sigmak, f->s_min);
  const double sb = f->sigman * std::pow(2.0, -f->o_min);
  if (sa > sb) {
    Smooth(octave, f->temp, octave, w, h, std::sqrt(sa * sa - sb * sb));
  }
  FillOctave(f, last_level);
  return VL_ERR_OK;
}

int ProcessNextOctave(VlSiftFilt* f) {
  if (f->o_cur == f->o_min + f->O - 1) return VL_ERR_EOF;
  const int s_best = std::min(f->s_min + f->S, f->s_max);
  const int w = f->octave_width;
  const int w2 = ShiftLeft(f->width, -(f->o_cur + 1));
  const int h2 = ShiftLeft(f->height, -(f->o_cur + 1));
  // Level s_best lies three levels after level s_min: no overlap.
  Downsample(Level(f, s_best), w, w2, h2, 1, Level(f, f->s_min));
  f->o_cur += 1;
  f->nkeys = 0;
  f->octave_width = w2;
  f->octave_height = h2;
  const float k = static_cast<float>(f->sigmak);
  const double sa = f->sigma0 * std::pow(k, static_cast<float>(f->s_min));
  const double sb = f->sigma0 * std::pow(k, static_cast<float>(s_best - f->S));
  if (sa > sb) {
    float* octave = Level(f, f->s_min);
    Smooth(octave, f->temp, octave, w2, h2, std::sqrt(sa * sa - sb * sb));
  }
  FillOctave(f, f->s_max);
  return VL_ERR_OK;
}

void Detect(VlSiftFilt* f) {
  const int w = f->octave_width, h = f->octave_height;
  f->nkeys = 0;
  const size_t plane = static_cast<size_t>(w) * h;
  for (int s = f->s_min; s <= f->s_max - 1; ++s) {
    Difference(Level(f, s), Level(f, s + 1), plane,
               f->dog + plane * (s - f->s_min));
  }
  const double threshold = 0.8 * f->peak_thresh;
  float above = static_cast<float>(threshold);
  if (above < threshold) above = std::nextafter(above, HUGE_VALF);
  std::vector<uint8_t> flags(std::max(w, 1), 0);
  for (int s = f->s_min + 1; s <= f->s_max - 2; ++s) {
    const float* level = f->dog + plane * (s - f->s_min);
    for (int y = 1; y < h - 1; ++y) {
      const float* rows[9];
      for (int r = 0; r < 9; ++r) {
        rows[r] =
            level +
            static_cast<ptrdiff_t>(r / 3 - 1) * static_cast<ptrdiff_t>(plane) +
            static_cast<ptrdiff_t>(y + r % 3 - 1) * w;
      }
      ExtremaRow(rows, w, above, flags.data());
      for (int x = 1; x < w - 1; ++x) {
        if (flags[x]) AddCandidate(f, x, y, s);
      }
    }
  }
  VlSiftKeypoint* kept = f->keys;
  for (int i = 0; i < f->nkeys; ++i) {
    VlSiftKeypoint k = f->keys[i];
    if (RefineKeypoint(f, &k)) *kept++ = k;
  }
  f->nkeys = static_cast<int>(kept - f->keys);
}

bool UpdateGradient(VlSiftFilt* f) {
  if (f->grad_o == f->o_cur) return true;
  const int w = f->octave_width, h = f->octave_height;
  if (w < 2 || h < 2) return false;  // below VLFeat's minimum octave
  const size_t plane = static_cast<size_t>(w) * h;
  for (int s = f->s_min + 1; s <= f->s_max - 2; ++s) {
    const float* src = Level(f, s);
    float* grad = f->grad + 2 * plane * (s - f->s_min - 1);
    for (int y = 0; y < h; ++y) {
      const float* mid = src + static_cast<size_t>(y) * w;
      const float* up = y > 0 ? mid - w : mid;
      const float* down = y < h - 1 ? mid + w : mid;
      GradientRow(up, mid, down, y > 0 && y < h - 1, w,
                  grad + 2 * static_cast<size_t>(y) * w);
    }
  }
  f->grad_o = f->o_cur;
  return true;
}

}  // namespace obsfm
