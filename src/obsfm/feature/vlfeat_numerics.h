#pragma once

// The numerics of vl/mathop.h and vl/sift.c that the vectorised SIFT stages
// (feature/vlfeat_dense.h) share. Every expression restates VLFeat's with
// its C types spelled out (where VLFeat mixes float and double, so does
// this code); the files that use it are compiled with -ffp-contract=off, as
// a fused multiply-add would round differently from VLFeat's separate
// operations.

#include <cmath>
#include <cstdint>
#include <cstring>

namespace obsfm::vlfeat {

#define OBSFM_DISPATCH \
  __attribute__((target_clones("avx512f", "avx2", "default")))

constexpr double kPi = 3.141592653589793;  // VL_PI
constexpr float kTwoPiF = static_cast<float>(2 * kPi);
constexpr float kEpsilonF = 1.19209290E-07F;         // VL_EPSILON_F
constexpr double kEpsilonD = 2.220446049250313e-16;  // VL_EPSILON_D
constexpr int kBins = 8;                             // NBO
constexpr int kSpatialBins = 4;                      // NBP

// ------------------------------------------------------------ numerics

inline float FastResqrt(float x) {  // vl_fast_resqrt_f
  const float xhalf = 0.5f * x;
  int32_t i;
  std::memcpy(&i, &x, sizeof(i));
  i = 0x5f3759df - (i >> 1);
  float u;
  std::memcpy(&u, &i, sizeof(u));
  u = u * (1.5f - xhalf * u * u);
  u = u * (1.5f - xhalf * u * u);
  return u;
}

inline float FastSqrt(float x) {  // vl_fast_sqrt_f
  const float r = x * FastResqrt(x);
  return (static_cast<double>(x) < 1e-8) ? 0.0f : r;
}

inline float FastAtan2(float y, float x) {  // vl_fast_atan2_f
  const float abs_y = std::fabs(y) + kEpsilonF;
  // VLFeat's two branches as selects: the same operations on each side.
  const bool right = x >= 0;
  const float r =
      (right ? x - abs_y : x + abs_y) / (right ? x + abs_y : abs_y - x);
  float angle =
      right ? static_cast<float>(kPi / 4) : static_cast<float>(3 * kPi / 4);
  angle += (0.1821F * r * r - 0.9675F) * r;
  return (y < 0) ? -angle : angle;
}

inline float Mod2Pi(float x) {  // vl_mod_2pi_f
  while (x > kTwoPiF) x -= kTwoPiF;
  while (x < 0.0F) x += kTwoPiF;
  return x;
}

// vl_mod_2pi_f for arguments that need at most one step each way; `bad`
// is set where another step would follow (the caller then redoes them
// with Mod2Pi).
inline float Mod2PiOneStep(float x, bool* bad) {
  x = x > kTwoPiF ? x - kTwoPiF : x;
  x = x < 0.0F ? x + kTwoPiF : x;
  *bad |= (x > kTwoPiF) | (x < 0.0F);
  return x;
}

// std::clamp on values (its references keep loops from vectorising).
inline int ClampInt(int v, int lo, int hi) {
  v = v < lo ? lo : v;
  return v > hi ? hi : v;
}

// VLFeat's expn_tab (exp(-k 25 / 256), k = 0 .. 256), with entry 257
// repeating 256: at x = 25 VLFeat reads one past its table, with weight 0.
struct ExpnTable {
  double values[258];
  ExpnTable() {
    for (int k = 0; k < 257; ++k) {
      values[k] = std::exp(-static_cast<double>(k) * (25.0 / 256));
    }
    values[257] = values[256];
  }
};
inline const ExpnTable& Expn() {
  static const ExpnTable table;
  return table;
}

// fast_expn, its early return as a select (the index clamped so that no
// lane reads outside the table).
inline double FastExpn(const double* table, double x) {
  const bool zero = x > 25.0;
  x *= 256 / 25.0;
  const int i = ClampInt(static_cast<int>(x), 0, 256);  // vl_floor_d, x >= 0
  const double r = x - i;
  const double a = table[i];
  const double b = table[i + 1];
  return zero ? 0.0 : a + r * (b - a);
}

inline int FloorF(float x) { return static_cast<int>(std::floor(x)); }

// Sixteen floats, loaded from and stored to any float address; the
// compiler maps them to one AVX-512, two AVX2 or four SSE registers.
typedef float Float16 __attribute__((vector_size(64), aligned(4)));

}  // namespace obsfm::vlfeat
