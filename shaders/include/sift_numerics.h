// VLFeat 0.9.21's SIFT numerics (vl/sift.c, vl/mathop.h) and COLMAP 3.8's
// descriptor quantiser, in single precision, written once for the GLSL
// shaders, the OpenCL kernels and the C++ CPU path (obsfm_dialect.h).
// VLFeat evaluates some steps in double (refinement, orientation
// histogram, descriptor geometry); these are float here, so every backend
// (including GPUs without fp64) runs the same code: the differences are
// bounded in feature/sift_numerics_test and the parity tests.
#ifndef OBSFM_SIFT_NUMERICS_H_
#define OBSFM_SIFT_NUMERICS_H_

#include "obsfm_dialect.h"

#define OBSFM_SIFT_PI 3.14159265358979f
// (float)(2 * VL_PI), as vl_mod_2pi_f uses it.
#define OBSFM_SIFT_TWO_PI 6.28318530717959f
// 2 pi - (float)(2 pi): the low part of 2 pi in double.
#define OBSFM_SIFT_TWO_PI_LOW -1.74845553e-7f
#define OBSFM_SIFT_EPSILON_F 1.19209290e-07f
#define OBSFM_SIFT_EXPN_SIZE 256
#define OBSFM_SIFT_EXPN_MAX 25.0f
// Orientation histogram bins and descriptor geometry (VLFeat's NBO, NBP).
#define OBSFM_SIFT_ORIENTATION_BINS 36
#define OBSFM_SIFT_MAX_ORIENTATIONS 4
#define OBSFM_SIFT_DESCRIPTOR_SIZE 128
#define OBSFM_SIFT_DESCRIPTOR_WORDS 32

// exp(-k * 25 / 256), k = 0..256: VLFeat's fast_expn table, rounded to
// float (checked against exp() in sift_numerics_test); the host uploads it.
#if defined(OBSFM_CPP)
inline constexpr float kObsfmSiftExpn[OBSFM_SIFT_EXPN_SIZE + 1] = {
    1.0f,
    0.906960607f,
    0.822577536f,
    0.74604547f,
    0.676633835f,
    0.613680243f,
    0.556583822f,
    0.504799604f,
    0.45783335f,
    0.415236831f,
    0.376603454f,
    0.341564506f,
    0.309785545f,
    0.280963302f,
    0.254822642f,
    0.231114104f,
    0.209611386f,
    0.190109268f,
    0.172421619f,
    0.156379625f,
    0.141830161f,
    0.128634363f,
    0.11666631f,
    0.105811745f,
    0.0959670842f,
    0.087038368f,
    0.0789403692f,
    0.0715958104f,
    0.0649345815f,
    0.0588931069f,
    0.0534137264f,
    0.0484441482f,
    0.0439369343f,
    0.039849069f,
    0.0361415371f,
    0.0327789485f,
    0.0297292173f,
    0.0269632284f,
    0.0244545862f,
    0.0221793465f,
    0.0201157946f,
    0.018244233f,
    0.0165468007f,
    0.0150072966f,
    0.013611027f,
    0.0123446658f,
    0.0111961253f,
    0.0101544447f,
    0.0092096813f,
    0.0083528189f,
    0.00757567724f,
    0.00687084114f,
    0.00623158226f,
    0.0056517995f,
    0.00512595987f,
    0.00464904355f,
    0.00421649963f,
    0.00382419908f,
    0.00346839777f,
    0.00314570032f,
    0.00285302638f,
    0.00258758245f,
    0.00234683533f,
    0.00212848722f,
    0.00193045416f,
    0.00175084593f,
    0.0015879483f,
    0.00144020654f,
    0.00130621064f,
    0.00118468155f,
    0.00107445952f,
    0.000974492461f,
    0.000883826287f,
    0.000801595626f,
    0.000727015664f,
    0.000659374578f,
    0.000598026789f,
    0.000542386726f,
    0.00049192342f,
    0.000446155173f,
    0.000404645165f,
    0.000366997236f,
    0.00033285204f,
    0.000301883701f,
    0.000273796613f,
    0.000248322758f,
    0.000225218959f,
    0.000204264725f,
    0.000185260054f,
    0.000168023573f,
    0.00015239077f,
    0.000138212417f,
    0.000125353225f,
    0.000113690439f,
    0.000103112754f,
    9.35192074e-05f,
    8.48182317e-05f,
    7.69268008e-05f,
    6.97695796e-05f,
    6.32782612e-05f,
    5.73908874e-05f,
    5.20512767e-05f,
    4.72084575e-05f,
    4.2816213e-05f,
    3.88326189e-05f,
    3.52196548e-05f,
    3.194284e-05f,
    2.89708987e-05f,
    2.62754638e-05f,
    2.38308112e-05f,
    2.16136068e-05f,
    1.96026904e-05f,
    1.77788679e-05f,
    1.61247335e-05f,
    1.46244975e-05f,
    1.32638434e-05f,
    1.20297836e-05f,
    1.09105404e-05f,
    9.89543059e-06f,
    8.97476548e-06f,
    8.1397593e-06f,
    7.3824408e-06f,
    6.69558312e-06f,
    6.07263019e-06f,
    5.50763616e-06f,
    4.99520911e-06f,
    4.53045823e-06f,
    4.108947e-06f,
    3.72665318e-06f,
    3.37992765e-06f,
    3.06546121e-06f,
    2.78025277e-06f,
    2.52157975e-06f,
    2.28697354e-06f,
    2.07419475e-06f,
    1.88121305e-06f,
    1.70618614e-06f,
    1.54744362e-06f,
    1.40347049e-06f,
    1.2728924e-06f,
    1.15446335e-06f,
    1.04705271e-06f,
    9.49635591e-07f,
    8.61282103e-07f,
    7.81148913e-07f,
    7.08471305e-07f,
    6.42555619e-07f,
    5.827726e-07f,
    5.28551823e-07f,
    4.79375672e-07f,
    4.34774847e-07f,
    3.94323678e-07f,
    3.57636054e-07f,
    3.24361821e-07f,
    2.94183394e-07f,
    2.66812748e-07f,
    2.41988658e-07f,
    2.19474174e-07f,
    1.9905444e-07f,
    1.80534528e-07f,
    1.6373771e-07f,
    1.48503659e-07f,
    1.34686971e-07f,
    1.22155782e-07f,
    1.10790481e-07f,
    1.00482602e-07f,
    9.11337636e-08f,
    8.26547364e-08f,
    7.49645892e-08f,
    6.79899301e-08f,
    6.16641884e-08f,
    5.59269893e-08f,
    5.07235782e-08f,
    4.60042884e-08f,
    4.17240749e-08f,
    3.78420957e-08f,
    3.43212889e-08f,
    3.11280566e-08f,
    2.82319217e-08f,
    2.56052424e-08f,
    2.32229453e-08f,
    2.10622968e-08f,
    1.9102675e-08f,
    1.73253731e-08f,
    1.57134306e-08f,
    1.42514631e-08f,
    1.29255158e-08f,
    1.17229337e-08f,
    1.06322391e-08f,
    9.64302238e-09f,
    8.74584138e-09f,
    7.93213406e-09f,
    7.19413285e-09f,
    6.52479537e-09f,
    5.91773253e-09f,
    5.36715028e-09f,
    4.86779372e-09f,
    4.41489734e-09f,
    4.00413791e-09f,
    3.63159547e-09f,
    3.29371419e-09f,
    2.98726888e-09f,
    2.70933542e-09f,
    2.4572604e-09f,
    2.22863838e-09f,
    2.02128736e-09f,
    1.83322801e-09f,
    1.66266556e-09f,
    1.50797219e-09f,
    1.36767142e-09f,
    1.2404241e-09f,
    1.12501586e-09f,
    1.02034503e-09f,
    9.25412746e-10f,
    8.39312952e-10f,
    7.61223751e-10f,
    6.90399959e-10f,
    6.26165619e-10f,
    5.67907554e-10f,
    5.15069765e-10f,
    4.67147987e-10f,
    4.23684837e-10f,
    3.84265453e-10f,
    3.48513635e-10f,
    3.16088156e-10f,
    2.86679513e-10f,
    2.60007016e-10f,
    2.35816117e-10f,
    2.13875931e-10f,
    1.93977057e-10f,
    1.75929549e-10f,
    1.5956117e-10f,
    1.44715698e-10f,
    1.3125144e-10f,
    1.19039889e-10f,
    1.07964492e-10f,
    9.79195405e-11f,
    8.88091684e-11f,
    8.05464168e-11f,
    7.30524252e-11f,
    6.62556746e-11f,
    6.00912861e-11f,
    5.45004319e-11f,
    4.9429745e-11f,
    4.48308335e-11f,
    4.06597984e-11f,
    3.68768349e-11f,
    3.34458398e-11f,
    3.03340582e-11f,
    2.75117967e-11f,
    2.4952115e-11f,
    2.26305866e-11f,
    2.05250504e-11f,
    1.8615413e-11f,
    1.6883446e-11f,
    1.5312621e-11f,
    1.38879437e-11f};
#endif

// vl_fast_resqrt_f: the bit-trick guess and two Newton steps.
OBSFM_FN float obsfm_fast_resqrt(float x) {
  OBSFM_PRECISE float xhalf = 0.5f * x;
  OBSFM_PRECISE float u = OBSFM_AS_FLOAT(0x5f3759df - (OBSFM_AS_INT(x) >> 1));
  OBSFM_PRECISE float t = xhalf * u;
  t = t * u;
  u = u * (1.5f - t);
  t = xhalf * u;
  t = t * u;
  u = u * (1.5f - t);
  return u;
}

// vl_fast_sqrt_f. Its test `x < 1e-8` (a double) is, for floats, `x <` the
// first float above 1e-8 (bits 0x322bcc78).
OBSFM_FN float obsfm_fast_sqrt(float x) {
  OBSFM_PRECISE float r = x * obsfm_fast_resqrt(x);
  return x < OBSFM_AS_FLOAT(0x322bcc78) ? 0.0f : r;
}

// vl_fast_atan2_f.
OBSFM_FN float obsfm_fast_atan2(float y, float x) {
  OBSFM_PRECISE float abs_y = OBSFM_FABS(y) + OBSFM_SIFT_EPSILON_F;
  OBSFM_PRECISE float r;
  OBSFM_PRECISE float angle;
  if (x >= 0.0f) {
    r = (x - abs_y) / (x + abs_y);
    angle = 0.785398163f;  // (float)(VL_PI / 4)
  } else {
    r = (x + abs_y) / (abs_y - x);
    angle = 2.35619449f;  // (float)(3 * VL_PI / 4)
  }
  OBSFM_PRECISE float c = 0.1821f * r;
  c = c * r;
  c = c - 0.9675f;
  c = c * r;
  angle = angle + c;
  return y < 0.0f ? -angle : angle;
}

// vl_mod_2pi_f.
OBSFM_FN float obsfm_mod_2pi(float x) {
  OBSFM_PRECISE float v = x;
  while (v > OBSFM_SIFT_TWO_PI) v = v - OBSFM_SIFT_TWO_PI;
  while (v < 0.0f) v = v + OBSFM_SIFT_TWO_PI;
  return v;
}

// VLFeat's gradient angle vl_mod_2pi_f(atan + 2*VL_PI): the sum is taken in
// double and rounded once to float; here the same sum from two floats
// (2 pi split in high and low parts, the rounding error of the high sum
// recovered exactly).
OBSFM_FN float obsfm_sift_gradient_angle(float gy, float gx) {
  OBSFM_PRECISE float a = obsfm_fast_atan2(gy, gx);
  OBSFM_PRECISE float s = a + OBSFM_SIFT_TWO_PI;
  OBSFM_PRECISE float bb = s - a;
  OBSFM_PRECISE float e1 = a - (s - bb);
  OBSFM_PRECISE float e2 = OBSFM_SIFT_TWO_PI - bb;
  OBSFM_PRECISE float e = e1 + e2;
  e = e + OBSFM_SIFT_TWO_PI_LOW;
  s = s + e;
  return obsfm_mod_2pi(s);
}

// VLFeat's fast_expn: exp(-x) for x in [0, 25] by linear interpolation in
// a table. The kernels read the table from a buffer (kObsfmSiftExpn
// uploaded, with entry 257 repeating 256: VLFeat reads one past its table
// at x = 25, where the weight of that entry is 0), as CPU Vulkan drivers
// copy a constant array indexed at run time on every use:
//   i = obsfm_expn_index(x); v = i < 0 ? 0 : obsfm_expn_lerp(x, i, t[i], t[i +
//   1])
#define OBSFM_SIFT_EXPN_TABLE_SIZE (OBSFM_SIFT_EXPN_SIZE + 2)
OBSFM_FN int obsfm_expn_index(float x) {
  if (x > OBSFM_SIFT_EXPN_MAX) return -1;
  OBSFM_PRECISE float t =
      x * (OBSFM_FLOAT(OBSFM_SIFT_EXPN_SIZE) / OBSFM_SIFT_EXPN_MAX);
  return OBSFM_INT(OBSFM_FLOOR(t));
}
OBSFM_FN float obsfm_expn_lerp(float x, int i, float a, float b) {
  OBSFM_PRECISE float t =
      x * (OBSFM_FLOAT(OBSFM_SIFT_EXPN_SIZE) / OBSFM_SIFT_EXPN_MAX);
  OBSFM_PRECISE float r = t - OBSFM_FLOAT(i);
  OBSFM_PRECISE float d = b - a;
  d = r * d;
  return a + d;
}
// fast_expn through a table `table` of OBSFM_SIFT_EXPN_TABLE_SIZE entries.
#define OBSFM_FAST_EXPN(table, x)                                              \
  (obsfm_expn_index(x) < 0                                                     \
       ? 0.0f                                                                  \
       : obsfm_expn_lerp((x), obsfm_expn_index(x), table[obsfm_expn_index(x)], \
                         table[obsfm_expn_index(x) + 1]))

#if defined(OBSFM_CPP)
// The table with its repeated last entry, as the kernels get it.
inline float obsfm_expn_table(int i) {
  return kObsfmSiftExpn[i < OBSFM_SIFT_EXPN_SIZE ? i : OBSFM_SIFT_EXPN_SIZE];
}
inline float obsfm_fast_expn(float x) {
  const int i = obsfm_expn_index(x);
  return i < 0 ? 0.0f
               : obsfm_expn_lerp(x, i, obsfm_expn_table(i),
                                 obsfm_expn_table(i + 1));
}
#endif

// 2^x for |x| < 100 from + and * only (the built-in exp2's precision
// differs by driver): 2^n exactly, 2^f on [0, 1) by its Taylor series to
// degree 9 (error below 1e-8).
OBSFM_FN float obsfm_exp2(float x) {
  OBSFM_PRECISE float n = OBSFM_FLOOR(x);
  OBSFM_PRECISE float f = x - n;
  OBSFM_PRECISE float p = 1.0178086009239696e-07f;
  p = p * f + 1.3215486790144305e-06f;
  p = p * f + 1.5252733804059838e-05f;
  p = p * f + 0.00015403530393381606f;
  p = p * f + 0.0013333558146428441f;
  p = p * f + 0.0096181291076284769f;
  p = p * f + 0.055504108664821576f;
  p = p * f + 0.24022650695910069f;
  p = p * f + 0.69314718055994529f;
  p = p * f + 1.0f;
  return p * OBSFM_AS_FLOAT((OBSFM_INT(n) + 127) << 23);
}

// sin and cos to about 1 ulp (the built-ins' precision is undefined in
// Vulkan): reduction by pi/4 in three parts, minimax polynomials on
// [-pi/4, pi/4]. `cosine` selects cos.
OBSFM_FN float obsfm_sin_or_cos(float x, bool cosine) {
  OBSFM_PRECISE float ax = OBSFM_FABS(x);
  int j = OBSFM_INT(ax * 1.27323954f);  // 4 / pi
  j = j + (j & 1);
  OBSFM_PRECISE float y = OBSFM_FLOAT(j);
  OBSFM_PRECISE float r = y * 0.78515625f;
  r = ax - r;
  OBSFM_PRECISE float r2 = y * 2.4187564849853515625e-4f;
  r = r - r2;
  r2 = y * 3.77489497744594108e-8f;
  r = r - r2;
  j = j & 7;
  // Quadrant: sin(x) = s0 sin(r) or s0 cos(r) by j, with signs.
  bool negative = false;
  if (cosine) {
    j = (j + 2) & 7;
  } else {
    negative = x < 0.0f;
  }
  if (j > 3) {
    negative = !negative;
    j = j - 4;
  }
  OBSFM_PRECISE float z = r * r;
  OBSFM_PRECISE float p;
  if (j == 2) {
    // cos(r)
    p = 2.443315711809948e-5f * z;
    p = p - 1.388731625493765e-3f;
    p = p * z;
    p = p + 4.166664568298827e-2f;
    p = p * z;
    p = p * z;
    OBSFM_PRECISE float h = 0.5f * z;
    p = p - h;
    p = p + 1.0f;
  } else {
    // sin(r)
    p = -1.9515295891e-4f * z;
    p = p + 8.3321608736e-3f;
    p = p * z;
    p = p - 1.6666654611e-1f;
    p = p * z;
    p = p * r;
    p = p + r;
  }
  return negative ? -p : p;
}

// One Gauss elimination of VLFeat's keypoint refinement. c[27] is the DoG
// around the keypoint, c[9 (ds + 1) + 3 (dy + 1) + dx + 1]; g receives
// Dx, Dy, Ds, Dxx, Dyy, Dss, Dxy, Dxs, Dys; b the offset (0 if singular).
OBSFM_FN void obsfm_sift_refine_step(OBSFM_INOUT float c[27],
                                     OBSFM_INOUT float g[9],
                                     OBSFM_INOUT float b[3]) {
  OBSFM_PRECISE float v2 = 2.0f * c[13];
  g[0] = 0.5f * (c[14] - c[12]);
  g[1] = 0.5f * (c[16] - c[10]);
  g[2] = 0.5f * (c[22] - c[4]);
  g[3] = (c[14] + c[12]) - v2;
  g[4] = (c[16] + c[10]) - v2;
  g[5] = (c[22] + c[4]) - v2;
  g[6] = 0.25f * (((c[17] + c[9]) - c[15]) - c[11]);
  g[7] = 0.25f * (((c[23] + c[3]) - c[21]) - c[5]);
  g[8] = 0.25f * (((c[25] + c[1]) - c[19]) - c[7]);
  // A column-major as VLFeat's Aat(i, j) = A[i + 3 j].
  OBSFM_PRECISE float A[9];
  A[0] = g[3];
  A[4] = g[4];
  A[8] = g[5];
  A[3] = g[6];
  A[1] = g[6];
  A[6] = g[7];
  A[2] = g[7];
  A[7] = g[8];
  A[5] = g[8];
  b[0] = -g[0];
  b[1] = -g[1];
  b[2] = -g[2];
  for (int j = 0; j < 3; ++j) {
    OBSFM_PRECISE float maxa = 0.0f;
    OBSFM_PRECISE float maxabsa = 0.0f;
    int maxi = -1;
    for (int i = j; i < 3; ++i) {
      OBSFM_PRECISE float a = A[i + 3 * j];
      if (OBSFM_FABS(a) > maxabsa) {
        maxa = a;
        maxabsa = OBSFM_FABS(a);
        maxi = i;
      }
    }
    if (maxabsa < 1e-10f) {
      b[0] = 0.0f;
      b[1] = 0.0f;
      b[2] = 0.0f;
      return;
    }
    const int i = maxi;
    for (int jj = j; jj < 3; ++jj) {
      OBSFM_PRECISE float tmp = A[i + 3 * jj];
      A[i + 3 * jj] = A[j + 3 * jj];
      A[j + 3 * jj] = tmp / maxa;
    }
    OBSFM_PRECISE float tmp = b[j];
    b[j] = b[i];
    b[i] = tmp;
    b[j] = b[j] / maxa;
    for (int ii = j + 1; ii < 3; ++ii) {
      OBSFM_PRECISE float x = A[ii + 3 * j];
      for (int jj = j; jj < 3; ++jj) {
        OBSFM_PRECISE float xa = x * A[j + 3 * jj];
        A[ii + 3 * jj] = A[ii + 3 * jj] - xa;
      }
      OBSFM_PRECISE float xb = x * b[j];
      b[ii] = b[ii] - xb;
    }
  }
  for (int i = 2; i > 0; --i) {
    OBSFM_PRECISE float x = b[i];
    for (int ii = i - 1; ii >= 0; --ii) {
      OBSFM_PRECISE float xa = x * A[ii + 3 * i];
      b[ii] = b[ii] - xa;
    }
  }
}

// VLFeat's acceptance of a refined keypoint: contrast above the peak
// threshold, the edge test, offsets under 1.5 and inside the octave.
OBSFM_FN bool obsfm_sift_keep(OBSFM_INOUT float g[9], OBSFM_INOUT float b[3],
                              float value, int x, int y, int s, int width,
                              int height, int s_min, int s_max,
                              float peak_threshold, float edge_threshold) {
  OBSFM_PRECISE float dot = g[0] * b[0];
  OBSFM_PRECISE float t = g[1] * b[1];
  dot = dot + t;
  t = g[2] * b[2];
  dot = dot + t;
  OBSFM_PRECISE float val = 0.5f * dot;
  val = value + val;
  OBSFM_PRECISE float tr = g[3] + g[4];
  OBSFM_PRECISE float det = g[3] * g[4];
  t = g[6] * g[6];
  det = det - t;
  OBSFM_PRECISE float score = tr * tr;
  score = score / det;
  OBSFM_PRECISE float te1 = edge_threshold + 1.0f;
  OBSFM_PRECISE float edge = te1 * te1;
  edge = edge / edge_threshold;
  OBSFM_PRECISE float xn = OBSFM_FLOAT(x) + b[0];
  OBSFM_PRECISE float yn = OBSFM_FLOAT(y) + b[1];
  OBSFM_PRECISE float sn = OBSFM_FLOAT(s) + b[2];
  return OBSFM_FABS(val) > peak_threshold && score < edge && score >= 0.0f &&
         OBSFM_FABS(b[0]) < 1.5f && OBSFM_FABS(b[1]) < 1.5f &&
         OBSFM_FABS(b[2]) < 1.5f && xn >= 0.0f &&
         xn <= OBSFM_FLOAT(width - 1) && yn >= 0.0f &&
         yn <= OBSFM_FLOAT(height - 1) && sn >= OBSFM_FLOAT(s_min) &&
         sn <= OBSFM_FLOAT(s_max);
}

// VLFeat's orientation histogram to angles: six box smoothings, then the
// peaks above 0.8 of the maximum, quadratically interpolated. Returns the
// number of angles (up to 4), written to angles; histogram is left as is.
OBSFM_FN int obsfm_sift_orientation_peaks(OBSFM_INOUT float histogram[36],
                                          OBSFM_INOUT float angles[4]) {
  const int nbins = OBSFM_SIFT_ORIENTATION_BINS;
  // VLFeat smooths in place, each bin from the old values of its
  // neighbours; here from a copy of the old values (an in-place loop
  // miscompiles on lavapipe).
  float hist[36];
  float old[36];
  for (int i = 0; i < nbins; ++i) hist[i] = histogram[i];
  for (int iter = 0; iter < 6; ++iter) {
    for (int i = 0; i < nbins; ++i) old[i] = hist[i];
    for (int i = 0; i < nbins; ++i) {
      OBSFM_PRECISE float sum = old[(i + nbins - 1) % nbins] + old[i];
      sum = sum + old[(i + 1) % nbins];
      hist[i] = sum / 3.0f;
    }
  }
  OBSFM_PRECISE float maxh = 0.0f;
  for (int i = 0; i < nbins; ++i) maxh = hist[i] > maxh ? hist[i] : maxh;
  OBSFM_PRECISE float limit = 0.8f * maxh;
  int n = 0;
  for (int i = 0; i < nbins && n < OBSFM_SIFT_MAX_ORIENTATIONS; ++i) {
    OBSFM_PRECISE float h0 = hist[i];
    OBSFM_PRECISE float hm = hist[(i - 1 + nbins) % nbins];
    OBSFM_PRECISE float hp = hist[(i + 1) % nbins];
    if (h0 > limit && h0 > hm && h0 > hp) {
      OBSFM_PRECISE float den = hp + hm;
      OBSFM_PRECISE float h2 = 2.0f * h0;
      den = den - h2;
      OBSFM_PRECISE float di = hp - hm;
      di = -0.5f * di;
      di = di / den;
      OBSFM_PRECISE float th = OBSFM_FLOAT(i) + di;
      th = th + 0.5f;
      th = (2.0f * OBSFM_SIFT_PI) * th;
      angles[n] = th / OBSFM_FLOAT(nbins);
      n = n + 1;
    }
  }
  return n;
}

// VLFeat's normalize_histogram over the 128 bins: L2 with its fast sqrt.
OBSFM_FN void obsfm_sift_normalize(OBSFM_INOUT float d[128]) {
  OBSFM_PRECISE float norm = 0.0f;
  for (int i = 0; i < OBSFM_SIFT_DESCRIPTOR_SIZE; ++i) {
    OBSFM_PRECISE float sq = d[i] * d[i];
    norm = norm + sq;
  }
  norm = obsfm_fast_sqrt(norm) + OBSFM_SIFT_EPSILON_F;
  for (int i = 0; i < OBSFM_SIFT_DESCRIPTOR_SIZE; ++i) d[i] = d[i] / norm;
}

// VLFeat's finishing of a raw descriptor: normalise, clamp at 0.2 (its
// double 0.2 against floats is `> 0.2f`), normalise again.
OBSFM_FN void obsfm_sift_finish_descriptor(OBSFM_INOUT float d[128]) {
  obsfm_sift_normalize(d);
  for (int i = 0; i < OBSFM_SIFT_DESCRIPTOR_SIZE; ++i) {
    d[i] = d[i] > 0.2f ? 0.2f : d[i];
  }
  obsfm_sift_normalize(d);
}

// round(v) for v >= 0, halves away from zero (std::round), exactly.
OBSFM_FN float obsfm_round_half_away(float v) {
  OBSFM_PRECISE float t = OBSFM_FLOOR(v);
  OBSFM_PRECISE float f = v - t;
  return f >= 0.5f ? t + 1.0f : t;
}

// Index in Lowe's (UBC) layout of VLFeat's bin i: the 8 orientations of
// each spatial cell run the other way round.
OBSFM_FN int obsfm_sift_ubc_index(int i) {
  const int cell = i / 8;
  const int b = i % 8;
  return 8 * cell + (8 - b) % 8;
}

// COLMAP 3.8's bytes of a VLFeat descriptor: L1-root (RootSIFT, else L2)
// normalised, min(255, round(512 v)), in UBC order, packed four bytes a
// word (byte k of the descriptor in bits 8 (k % 4) of words[k / 4]).
OBSFM_FN void obsfm_sift_quantize(OBSFM_INOUT float d[128], bool root_sift,
                                  OBSFM_INOUT uint words[32]) {
  OBSFM_PRECISE float norm = 0.0f;
  for (int i = 0; i < OBSFM_SIFT_DESCRIPTOR_SIZE; ++i) {
    OBSFM_PRECISE float sq = root_sift ? OBSFM_FABS(d[i]) : d[i] * d[i];
    norm = norm + sq;
  }
  if (!root_sift) norm = OBSFM_SQRT(norm);
  for (int w = 0; w < OBSFM_SIFT_DESCRIPTOR_WORDS; ++w) words[w] = 0u;
  for (int i = 0; i < OBSFM_SIFT_DESCRIPTOR_SIZE; ++i) {
    OBSFM_PRECISE float v = norm > 0.0f ? d[i] / norm : d[i];
    if (root_sift) v = OBSFM_SQRT(v);
    OBSFM_PRECISE float q = obsfm_round_half_away(512.0f * v);
    const uint byte = OBSFM_UINT(q > 255.0f ? 255.0f : q);
    const int k = obsfm_sift_ubc_index(i);
    words[k / 4] = words[k / 4] | (byte << OBSFM_UINT(8 * (k % 4)));
  }
}

#endif  // OBSFM_SIFT_NUMERICS_H_
