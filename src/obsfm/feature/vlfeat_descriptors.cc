// The orientations and descriptors of vl/sift.c (feature/vlfeat_dense.h),
// vectorised.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "obsfm/feature/vlfeat_dense.h"
#include "obsfm/feature/vlfeat_numerics.h"

namespace obsfm {
namespace {

using namespace vlfeat;  // NOLINT: VLFeat's numerics, named as in vl/

// ------------------------------------------------------- descriptors

// What every sample of one keypoint's window shares.
struct Window {
  double x, y;         // keypoint in octave pixels
  int xi, yi;          // its pixel
  double st0, ct0;     // sin and cos of the angle
  double angle0;       // the angle
  double sbp;          // SBP: a spatial bin's side
  double two_wsigma2;  // 2 wsigma^2 of the Gaussian window
  const double* expn;  // fast_expn's table
};

constexpr int kRowChunk = 128;

// A row chunk's samples, computed in passes (one kind of arithmetic a
// loop, so that each vectorises). Results: per sample the four spatial
// bins' offsets (dbinx, dbiny = 00, 01, 10, 11), the two orientation bins
// and the eight weights, 0 where VLFeat's loop adds nothing (offsets then
// clamped into the histogram: adding +0 leaves a bin as it is, as every
// weight is >= +0).
struct Samples {
  float mod[kRowChunk], angle[kRowChunk];
  float dx[kRowChunk], dy[kRowChunk];  // from the keypoint, in pixels
  float nx[kRowChunk], ny[kRowChunk], nt[kRowChunk], win[kRowChunk];
  int spatial[4][kRowChunk];
  int orient[2][kRowChunk];
  float weight[8][kRowChunk];
  int any[kRowChunk];
};

// nt = NBO theta / 2 pi of each sample's angle, with VLFeat's
// vl_mod_2pi_f exactly.
void OrientationsExact(const Window& wd, int n, Samples* s) {
  for (int i = 0; i < n; ++i) {
    const float theta = Mod2Pi(static_cast<float>(s->angle[i] - wd.angle0));
    s->nt[i] = static_cast<float>(kBins * theta / (2 * kPi));
  }
}

// The bins and weights from nx, ny, nt, win and mod.
inline void Bins(int n, Samples* s) {
  const int half = kSpatialBins / 2;
  for (int i = 0; i < n; ++i) {
    const float nx = s->nx[i], ny = s->ny[i], nt = s->nt[i];
    const int binx = FloorF(static_cast<float>(nx - 0.5));
    const int biny = FloorF(static_cast<float>(ny - 0.5));
    const int bint = FloorF(nt);
    const float rbinx = static_cast<float>(nx - (binx + 0.5));
    const float rbiny = static_cast<float>(ny - (biny + 0.5));
    const float rbint = nt - bint;
    const float wm = s->win[i] * s->mod[i];
    const float at0 = std::fabs(1 - rbint), at1 = std::fabs(0 - rbint);
    int any = 0;
    for (int c = 0; c < 4; ++c) {
      const int dbinx = c / 2, dbiny = c % 2;
      const int bx = binx + dbinx, by = biny + dbiny;
      const bool in = (bx >= -half) & (bx < half) & (by >= -half) & (by < half);
      any |= in;
      const float wx = wm * std::fabs((1 - dbinx) - rbinx);
      const float wxy = wx * std::fabs((1 - dbiny) - rbiny);
      s->weight[2 * c][i] = in ? wxy * at0 : 0.0f;
      s->weight[2 * c + 1][i] = in ? wxy * at1 : 0.0f;
      const int cx = ClampInt(bx, -half, half - 1) + half;
      const int cy = ClampInt(by, -half, half - 1) + half;
      s->spatial[c][i] = cy * kBins * kSpatialBins + cx * kBins;
    }
    s->orient[0][i] = bint & (kBins - 1);  // bint >= 0: % NBO
    s->orient[1][i] = (bint + 1) & (kBins - 1);
    s->any[i] = any;
  }
}

// The samples of a chunk whose gradients (mod, angle) and offsets (dx,
// dy) are filled in, computed for n rounded up to whole vectors (the extra
// samples, with gradient 0 along the keypoint's angle, are never
// accumulated).
OBSFM_DISPATCH void SampleChunk(const Window& wd, int n, Samples* s) {
  const int padded = (n + 15) & ~15;
  for (int i = n; i < padded; ++i) {
    s->mod[i] = 0.0f;
    s->angle[i] = static_cast<float>(wd.angle0);
    s->dx[i] = s->dy[i] = 0.0f;
  }
  for (int i = 0; i < padded; ++i) {
    const float dx = s->dx[i], dy = s->dy[i];
    s->nx[i] = static_cast<float>((wd.ct0 * dx + wd.st0 * dy) / wd.sbp);
    s->ny[i] = static_cast<float>((-wd.st0 * dx + wd.ct0 * dy) / wd.sbp);
  }
  int bad = 0;
  for (int i = 0; i < padded; ++i) {
    bool lane_bad = false;
    const float theta =
        Mod2PiOneStep(static_cast<float>(s->angle[i] - wd.angle0), &lane_bad);
    bad |= lane_bad;
    s->nt[i] = static_cast<float>(kBins * theta / (2 * kPi));
  }
  if (bad != 0) OrientationsExact(wd, padded, s);
  for (int i = 0; i < padded; ++i) {
    const float nx = s->nx[i], ny = s->ny[i];
    s->win[i] = static_cast<float>(
        FastExpn(wd.expn, (nx * nx + ny * ny) / wd.two_wsigma2));
  }
  Bins(padded, s);
}

// Narrows [*begin, *end] (dxi) to the samples of the row at dy that can
// reach a bin: |nx| and |ny| below NBP / 2 + 1 / 2, with a pixel of slack
// on each side (the samples left out add nothing in VLFeat's loop).
void ReachingSamples(const Window& wd, float dy, int* begin, int* end) {
  const double reach = (kSpatialBins / 2 + 0.5) * wd.sbp;  // in pixels
  double lo = -1e30, hi = 1e30;  // dx = (xi + dxi) - x
  // a dx + b within (-reach, reach), for nx (a = ct0, b = st0 dy) and ny.
  const double lines[2][2] = {{wd.ct0, wd.st0 * dy}, {-wd.st0, wd.ct0 * dy}};
  for (const auto& line : lines) {
    const double a = line[0], b = line[1];
    if (std::fabs(a) < 1e-9) {
      if (std::fabs(b) > reach + 1) *end = *begin - 1;
      continue;
    }
    double l = (-reach - b) / a, h = (reach - b) / a;
    if (l > h) std::swap(l, h);
    lo = std::max(lo, l);
    hi = std::min(hi, h);
  }
  if (lo > hi) {
    *end = *begin - 1;
    return;
  }
  const double offset = wd.x - wd.xi;  // dxi = dx + x - xi
  *begin = std::max(*begin, static_cast<int>(std::floor(lo + offset)) - 1);
  *end = std::min(*end, static_cast<int>(std::ceil(hi + offset)) + 1);
}

float NormalizeHistogram(float* d, int n) {  // normalize_histogram
  float norm = 0.0;
  for (int i = 0; i < n; ++i) norm += d[i] * d[i];
  norm = FastSqrt(norm) + kEpsilonF;
  for (int i = 0; i < n; ++i) d[i] /= norm;
  return norm;
}

// ------------------------------------------------- descriptor batches

// The samples dxi .. dxi + n - 1 of one row of a descriptor's window.
struct RowSegment {
  int dxi, n;
  float dy;
  const float* grad;  // gradients of sample dxi
};

// A descriptor to compute: its window, its rows' samples in VLFeat's
// raster order, and its 128 floats (zeroed).
struct DescriptorJob {
  Window wd;
  std::vector<RowSegment> rows;
  float* out = nullptr;
  size_t row = 0;  // the next samples to fill a chunk with: rows[row],
  int offset = 0;  // from sample `offset` on

  bool Done() const { return row == rows.size(); }
  // The next up to kRowChunk samples, across rows, into s; their number.
  int FillChunk(Samples* s) {
    int n = 0;
    for (; row < rows.size() && n < kRowChunk; ++row, offset = 0) {
      const RowSegment& r = rows[row];
      const int take = std::min(r.n - offset, kRowChunk - n);
      const float* grad = r.grad + 2 * offset;
      const int dxi = wd.xi + r.dxi + offset;
      for (int k = 0; k < take; ++k) {
        s->mod[n + k] = grad[2 * k];
        s->angle[n + k] = grad[2 * k + 1];
        s->dx[n + k] = static_cast<float>((dxi + k) - wd.x);
        s->dy[n + k] = r.dy;
      }
      n += take;
      if (take < r.n - offset) {
        offset += take;
        break;
      }
    }
    return n;
  }
};

// What vl_sift_calc_keypoint_descriptor does before its loop; false where
// it returns first (nothing written) or where VLFeat's own call has done
// the work (octaves below its minimum size).
bool PrepareDescriptor(VlSiftFilt* f, const VlSiftKeypoint* k, double angle0,
                       float* descriptor, DescriptorJob* job) {
  const double xper = std::pow(2.0, f->o_cur);
  const int w = f->octave_width, h = f->octave_height;
  Window& wd = job->wd;
  wd.x = k->x / xper;
  wd.y = k->y / xper;
  const double sigma = k->sigma / xper;
  wd.xi = static_cast<int>(wd.x + 0.5);
  wd.yi = static_cast<int>(wd.y + 0.5);
  const int si = k->is;
  wd.st0 = std::sin(angle0);
  wd.ct0 = std::cos(angle0);
  wd.angle0 = angle0;
  wd.sbp = f->magnif * sigma + kEpsilonD;
  const int W = static_cast<int>(
      std::floor(std::sqrt(2.0) * wd.sbp * (kSpatialBins + 1) / 2.0 + 0.5));
  if (k->o != f->o_cur || wd.xi < 0 || wd.xi >= w || wd.yi < 0 ||
      wd.yi >= h - 1 || si < f->s_min + 1 || si > f->s_max - 2) {
    return false;
  }
  if (!UpdateGradient(f)) {
    vl_sift_calc_keypoint_descriptor(f, descriptor, k, angle0);
    return false;
  }
  const float wsigma = static_cast<float>(f->windowSize);
  wd.two_wsigma2 = 2.0 * wsigma * wsigma;
  wd.expn = Expn().values;
  std::memset(descriptor, 0,
              sizeof(float) * kBins * kSpatialBins * kSpatialBins);
  job->out = descriptor;
  const float* pt = f->grad + 2 * wd.xi + 2 * static_cast<size_t>(wd.yi) * w +
                    2 * static_cast<size_t>(w) * h * (si - f->s_min - 1);
  const int x0 = std::max(-W, 1 - wd.xi), x1 = std::min(W, w - wd.xi - 2);
  for (int dyi = std::max(-W, 1 - wd.yi); dyi <= std::min(W, h - wd.yi - 2);
       ++dyi) {
    const float dy = static_cast<float>((wd.yi + dyi) - wd.y);
    const float* row = pt + 2 * static_cast<ptrdiff_t>(dyi) * w;
    int begin = x0, end = x1;
    ReachingSamples(wd, dy, &begin, &end);
    if (begin <= end) {
      job->rows.push_back({begin, end - begin + 1, dy, row + 2 * begin});
    }
  }
  return true;
}

inline void AccumulateSample(const Samples& s, int i, float* hist) {
  if (!s.any[i]) return;
  const int t0 = s.orient[0][i], t1 = s.orient[1][i];
  for (int c = 0; c < 4; ++c) {
    float* bins = hist + s.spatial[c][i];
    bins[t0] += s.weight[2 * c][i];
    bins[t1] += s.weight[2 * c + 1][i];
  }
}

// The samples of job a (and of b, when given) into their histograms, in
// chunks of kRowChunk samples that run on across rows, a chunk of one
// beside a chunk of the other.
void RunDescriptors(DescriptorJob* a, DescriptorJob* b, Samples* sa,
                    Samples* sb) {
  while (!a->Done() || (b && !b->Done())) {
    int ka = 0, kb = 0;
    if (!a->Done()) {
      ka = a->FillChunk(sa);
      SampleChunk(a->wd, ka, sa);
    }
    if (b && !b->Done()) {
      kb = b->FillChunk(sb);
      SampleChunk(b->wd, kb, sb);
    }
    const int both = std::min(ka, kb);
    for (int i = 0; i < both; ++i) {
      AccumulateSample(*sa, i, a->out);
      AccumulateSample(*sb, i, b->out);
    }
    for (int i = both; i < ka; ++i) AccumulateSample(*sa, i, a->out);
    for (int i = both; i < kb; ++i) AccumulateSample(*sb, i, b->out);
  }
}

// VLFeat's normalisation, clamp at 0.2 and normalisation again.
void FinishDescriptor(const VlSiftFilt* f, float* descriptor) {
  const int total = kBins * kSpatialBins * kSpatialBins;
  const float norm = NormalizeHistogram(descriptor, total);
  if (f->norm_thresh && norm < f->norm_thresh) {
    std::fill(descriptor, descriptor + total, 0.0f);
    return;
  }
  for (int b = 0; b < total; ++b) {
    if (descriptor[b] > 0.2) descriptor[b] = static_cast<float>(0.2);
  }
  NormalizeHistogram(descriptor, total);
}

// ---------------------------------------------------------- quantiser

// The inner work of QuantizeDescriptor, in clones (the baseline has no
// vector floor).
OBSFM_DISPATCH void QuantizeValues(const float* d, bool root_sift, float* q) {
  float norm = 0.0f;  // in index order, as obsfm_sift_quantize
  for (int i = 0; i < kBins * kSpatialBins * kSpatialBins; ++i) {
    norm += root_sift ? std::fabs(d[i]) : d[i] * d[i];
  }
  if (!root_sift) norm = std::sqrt(norm);
  for (int i = 0; i < kBins * kSpatialBins * kSpatialBins; ++i) {
    float v = norm > 0.0f ? d[i] / norm : d[i];
    if (root_sift) v = std::sqrt(v);
    const float s = 512.0f * v;
    const float t = std::floor(s);  // obsfm_round_half_away
    const float r = s - t >= 0.5f ? t + 1.0f : t;
    q[i] = r > 255.0f ? 255.0f : r;
  }
}

// ------------------------------------------------------- orientations

constexpr int kOrientationBins = 36;

// A chunk of an orientation window's samples, across rows: their
// gradients and offsets from the keypoint (filled in), then per sample
// whether it lies in the disc, its two bins and their weights.
struct OrientationSamples {
  float mod[kRowChunk], ang[kRowChunk];
  double dx[kRowChunk], dy2[kRowChunk];
  int in[kRowChunk];
  int lo[kRowChunk], hi[kRowChunk];
  double wlo[kRowChunk], whi[kRowChunk];
};

inline int WrapBin(int b) {  // % 36 for b in [-36, 71], clamped beyond
  b = b < 0 ? b + kOrientationBins : b;
  b = b >= kOrientationBins ? b - kOrientationBins : b;
  return ClampInt(b, 0, kOrientationBins - 1);
}

// vl_sift_calc_keypoint_orientations' loop body for the n samples of a
// chunk.
OBSFM_DISPATCH void OrientationChunk(int n, double limit, double two_s2,
                                     const double* expn,
                                     OrientationSamples* s) {
  for (int i = 0; i < n; ++i) {
    const double dx = s->dx[i];
    const double r2 = dx * dx + s->dy2[i];
    const double wgt = FastExpn(expn, r2 / two_s2);
    const double mod = s->mod[i];
    const double ang = s->ang[i];
    const double fbin = kOrientationBins * ang / (2 * kPi);
    const int bin = static_cast<int>(std::floor(fbin - 0.5));
    const double rbin = fbin - bin - 0.5;
    s->in[i] = r2 < limit;
    s->wlo[i] = (1 - rbin) * mod * wgt;
    s->whi[i] = rbin * mod * wgt;
    s->lo[i] = WrapBin(bin + kOrientationBins);
    s->hi[i] = WrapBin(bin + 1);
  }
}

// Adds the chunk's samples in the disc to the histogram, in order.
void AccumulateOrientations(const OrientationSamples& s, int n, double* hist) {
  for (int i = 0; i < n; ++i) {
    if (!s.in[i]) continue;
    hist[s.lo[i]] += s.wlo[i];
    hist[s.hi[i]] += s.whi[i];
  }
}

}  // namespace

int CalcKeypointOrientations(VlSiftFilt* f, double angles[4],
                             const VlSiftKeypoint* k) {
  const double winf = 1.5;
  const double xper = std::pow(2.0, f->o_cur);
  const int w = f->octave_width, h = f->octave_height;
  const double x = k->x / xper, y = k->y / xper, sigma = k->sigma / xper;
  const int xi = static_cast<int>(x + 0.5), yi = static_cast<int>(y + 0.5);
  const int si = k->is;
  const double sigmaw = winf * sigma;
  const int W = std::max(static_cast<int>(std::floor(3.0 * sigmaw)), 1);
  if (k->o != f->o_cur) return 0;
  if (xi < 0 || xi > w - 1 || yi < 0 || yi > h - 1 || si < f->s_min + 1 ||
      si > f->s_max - 2) {
    return 0;
  }
  if (!UpdateGradient(f))
    return vl_sift_calc_keypoint_orientations(f, angles, k);
  double hist[kOrientationBins] = {};
  const float* pt = f->grad + 2 * xi + 2 * static_cast<size_t>(w) * yi +
                    2 * static_cast<size_t>(w) * h * (si - f->s_min - 1);
  const double limit = W * W + 0.6;
  const double two_s2 = 2 * sigmaw * sigmaw;
  const int x0 = std::max(-W, -xi), x1 = std::min(W, w - 1 - xi);
  OrientationSamples samples;
  int n = 0;
  for (int ys = std::max(-W, -yi); ys <= std::min(W, h - 1 - yi); ++ys) {
    const double dy = static_cast<double>(yi + ys) - y;
    const double dy2 = dy * dy;
    const float* row = pt + 2 * static_cast<ptrdiff_t>(w) * ys;
    // The row's samples that can lie in the disc (dx^2 + dy^2 < limit),
    // with a sample of slack each side: those left out add nothing.
    const double half = std::sqrt(std::max(0.0, limit - dy2));
    const int begin =
        std::max(x0, static_cast<int>(std::ceil(x - half)) - xi - 1);
    const int end =
        std::min(x1, static_cast<int>(std::floor(x + half)) - xi + 1);
    for (int xs = begin; xs <= end; ++xs) {
      samples.mod[n] = row[2 * xs];
      samples.ang[n] = row[2 * xs + 1];
      samples.dx[n] = static_cast<double>(xi + xs) - x;
      samples.dy2[n] = dy2;
      if (++n == kRowChunk) {
        OrientationChunk(n, limit, two_s2, Expn().values, &samples);
        AccumulateOrientations(samples, n, hist);
        n = 0;
      }
    }
  }
  OrientationChunk(n, limit, two_s2, Expn().values, &samples);
  AccumulateOrientations(samples, n, hist);
  // VLFeat's six circular box smoothings, then its peaks.
  const int nbins = kOrientationBins;
  for (int iter = 0; iter < 6; iter++) {
    double prev = hist[nbins - 1];
    const double first = hist[0];
    int i;
    for (i = 0; i < nbins - 1; i++) {
      const double newh = (prev + hist[i] + hist[(i + 1) % nbins]) / 3.0;
      prev = hist[i];
      hist[i] = newh;
    }
    hist[i] = (prev + hist[i] + first) / 3.0;
  }
  double maxh = 0;
  for (int i = 0; i < nbins; ++i) maxh = std::max(maxh, hist[i]);
  int nangles = 0;
  for (int i = 0; i < nbins; ++i) {
    const double h0 = hist[i];
    const double hm = hist[(i - 1 + nbins) % nbins];
    const double hp = hist[(i + 1 + nbins) % nbins];
    if (h0 > 0.8 * maxh && h0 > hm && h0 > hp) {
      const double di = -0.5 * (hp - hm) / (hp + hm - 2 * h0);
      const double th = 2 * kPi * (i + di + 0.5) / nbins;
      angles[nangles++] = th;
      if (nangles == 4) break;
    }
  }
  return nangles;
}

void CalcKeypointDescriptor(VlSiftFilt* f, float* descriptor,
                            const VlSiftKeypoint* k, double angle0) {
  CalcKeypointDescriptors(f, 1, &k, &angle0, &descriptor);
}

void CalcKeypointDescriptors(VlSiftFilt* f, int count,
                             const VlSiftKeypoint* const* keypoints,
                             const double* angles, float* const* descriptors) {
  std::vector<DescriptorJob> jobs;
  jobs.reserve(count);
  for (int i = 0; i < count; ++i) {
    DescriptorJob job;
    if (PrepareDescriptor(f, keypoints[i], angles[i], descriptors[i], &job)) {
      jobs.push_back(std::move(job));
    }
  }
  // Two histograms at a time: each sums its own samples in VLFeat's order,
  // and the two chains of additions overlap.
  Samples a, b;
  for (size_t i = 0; i < jobs.size(); i += 2) {
    DescriptorJob* second = i + 1 < jobs.size() ? &jobs[i + 1] : nullptr;
    RunDescriptors(&jobs[i], second, &a, &b);
  }
  for (const DescriptorJob& job : jobs) FinishDescriptor(f, job.out);
}

void QuantizeDescriptor(const float* descriptor, bool root_sift,
                        uint8_t* bytes) {
  constexpr int kSize = kBins * kSpatialBins * kSpatialBins;
  float q[kSize];
  QuantizeValues(descriptor, root_sift, q);
  for (int i = 0; i < kSize; ++i) {  // UBC: each cell's orientations reversed
    const int cell = i / kBins, b = i % kBins;
    bytes[kBins * cell + (kBins - b) % kBins] = static_cast<uint8_t>(q[i]);
  }
}

}  // namespace obsfm
