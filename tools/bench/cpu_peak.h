// The multiply-add peak of one core of this CPU, measured by a loop of
// independent instructions on registers: the yardstick the benches state
// their kernels' shares against.
#pragma once

#include <immintrin.h>

#include "obsfm/util/timer.h"

namespace obsfm {

// Multiply-adds a second of one core in a loop of independent
// instructions on registers: AVX-512 VNNI (64 uint8 x int8 a vpdpbusd) and
// fp32 FMA (8 a 256-bit vfmadd; AVX2 with FMA, what OpenBLAS runs here).
inline constexpr int kPeakChains = 12;
inline constexpr long kPeakIterations = 20'000'000;

__attribute__((target("avx512f,avx512bw,avx512vnni"))) inline double
VnniPeak() {
  __m512i acc[kPeakChains];
  for (auto& a : acc) a = _mm512_setzero_si512();
  volatile int seed = 0x01010101;  // not known to the compiler
  const __m512i x = _mm512_set1_epi32(seed);
  Timer timer;
  for (long i = 0; i < kPeakIterations; ++i) {
#pragma GCC unroll 16
    for (auto& a : acc) a = _mm512_dpbusd_epi32(a, x, x);
  }
  for (int c = 1; c < kPeakChains; ++c) {
    acc[0] = _mm512_add_epi32(acc[0], acc[c]);
  }
  int sink[16];
  _mm512_storeu_si512(sink, acc[0]);
  const double s = timer.ElapsedSeconds();
  return sink[0] == 42 ? 0 : 64.0 * kPeakChains * kPeakIterations / s;
}

__attribute__((target("avx2,fma"))) inline double FmaPeak() {
  __m256 acc[kPeakChains];
  for (auto& a : acc) a = _mm256_setzero_ps();
  volatile float seed = 1e-9f;
  const __m256 x = _mm256_set1_ps(seed);
  Timer timer;
  for (long i = 0; i < kPeakIterations; ++i) {
#pragma GCC unroll 16
    for (auto& a : acc) a = _mm256_fmadd_ps(a, x, x);
  }
  for (int c = 1; c < kPeakChains; ++c) {
    acc[0] = _mm256_add_ps(acc[0], acc[c]);
  }
  float sink[8];
  _mm256_storeu_ps(sink, acc[0]);
  const double s = timer.ElapsedSeconds();
  return sink[0] == 42 ? 0 : 8.0 * kPeakChains * kPeakIterations / s;
}

}  // namespace obsfm
