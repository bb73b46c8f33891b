// shaders/include/sift_numerics.h built as C++ against VLFeat's own
// functions (vl/mathop.h) and formulas (vl/sift.c, COLMAP's quantiser): the
// oracle the device kernels are held to in host/gpu_sift_test.
#include "sift_numerics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "obsfm/compute/image_ops.h"
#include "obsfm/feature/sift_plan.h"

extern "C" {
#include <vl/mathop.h>
}

namespace obsfm {
namespace {

TEST(SiftNumerics, FastMathIsVlfeatsBitForBit) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int i = 0; i < 100000; ++i) {
    const float y = u(rng), x = u(rng);
    ASSERT_EQ(obsfm_fast_atan2(y, x), vl_fast_atan2_f(y, x)) << y << " " << x;
    // update_gradient: the angle plus 2 pi is summed in double.
    ASSERT_EQ(obsfm_sift_gradient_angle(y, x),
              vl_mod_2pi_f(vl_fast_atan2_f(y, x) + 2 * VL_PI))
        << y << " " << x;
    const float s = std::abs(x) * std::pow(10.f, -10 * std::abs(y));
    ASSERT_EQ(obsfm_fast_sqrt(s), vl_fast_sqrt_f(s)) << s;
    const float a = 8 * x;
    ASSERT_EQ(obsfm_mod_2pi(a), vl_mod_2pi_f(a)) << a;
  }
  // The threshold of vl_fast_sqrt_f on both sides of 1e-8.
  for (float s = 0.99e-8f; s < 1.01e-8f; s = std::nextafter(s, 1.f)) {
    ASSERT_EQ(obsfm_fast_sqrt(s), vl_fast_sqrt_f(s)) << s;
  }
}

TEST(SiftNumerics, ExpnIsVlfeatsTableInterpolation) {
  for (int k = 0; k <= OBSFM_SIFT_EXPN_SIZE; ++k) {
    EXPECT_EQ(kObsfmSiftExpn[k], static_cast<float>(std::exp(-k * 25.0 / 256)));
  }
  // VLFeat's fast_expn, in double from a double table.
  auto vlfeat = [](double x) {
    if (x > 25.0) return 0.0;
    x *= 256 / 25.0;
    const int i = static_cast<int>(std::floor(x));
    const double r = x - i, a = std::exp(-i * 25.0 / 256),
                 b = std::exp(-(i + 1) * 25.0 / 256);
    return a + r * (b - a);
  };
  for (double t = 0; t <= 25.5; t += 0.001) {
    const float x = static_cast<float>(t);
    ASSERT_NEAR(obsfm_fast_expn(x), vlfeat(x), 1e-6 * vlfeat(x) + 1e-12) << x;
  }
  EXPECT_EQ(obsfm_fast_expn(25.0f), kObsfmSiftExpn[OBSFM_SIFT_EXPN_SIZE]);
}

TEST(SiftNumerics, SinCosAndExp2AreWithinAnUlpOrTwo) {
  for (float x = 0; x < 6.3f; x += 1e-4f) {
    ASSERT_NEAR(obsfm_sin_or_cos(x, false), std::sin(x), 2.5e-7) << x;
    ASSERT_NEAR(obsfm_sin_or_cos(x, true), std::cos(x), 2.5e-7) << x;
    ASSERT_NEAR(obsfm_sin_or_cos(-x, false), -std::sin(x), 2.5e-7) << x;
  }
  for (float x = -2; x < 3; x += 1e-4f) {
    ASSERT_NEAR(obsfm_exp2(x), std::exp2(x), 3e-7 * std::exp2(x)) << x;
  }
  EXPECT_EQ(obsfm_exp2(1.0f), 2.0f);
  EXPECT_EQ(obsfm_exp2(-1.0f), 0.5f);
}

TEST(SiftNumerics, RoundingIsHalfAwayFromZero) {
  for (float v : {0.0f, 0.49999997f, 0.5f, 1.5f, 2.5f, 254.5f, 255.49998f}) {
    EXPECT_EQ(obsfm_round_half_away(v), std::round(v)) << v;
  }
}

TEST(SiftNumerics, QuantiserIsColmapsWithinAByte) {
  // COLMAP 3.8: L1 normalise, sqrt, min(255, round(512 v)), then the UBC
  // order (orientation bins of each cell reversed, bin 0 kept).
  std::mt19937 rng(5);
  std::exponential_distribution<float> e(8);
  size_t same = 0, total = 0;
  for (int n = 0; n < 2000; ++n) {
    float d[128];
    for (float& v : d) v = std::min(0.2f, e(rng));
    double l1 = 0;
    for (float v : d) l1 += v;
    const SiftDescriptorBytes ours = QuantizeVlfeatDescriptor(d, true);
    for (int cell = 0; cell < 16; ++cell) {
      for (int b = 0; b < 8; ++b) {
        const double v = std::sqrt(d[8 * cell + b] / l1);
        const int colmap =
            static_cast<int>(std::min(255.0, std::round(512.0 * v)));
        const int got = ours[8 * cell + (8 - b) % 8];
        ASSERT_LE(std::abs(got - colmap), 1);
        same += got == colmap;
        ++total;
      }
    }
  }
  EXPECT_GE(static_cast<double>(same) / total, 0.999);
}

TEST(SiftNumerics, VlfeatsBlurKernelIsNormalisedAndSymmetric) {
  for (double sigma : {0.5, 1.2489, 1.6, 3.2}) {
    const std::vector<float> w = GaussianKernel(sigma);
    const int r = static_cast<int>(w.size()) / 2;
    EXPECT_EQ(r, std::max(1, static_cast<int>(std::ceil(4 * sigma))));
    double sum = 0;
    for (int k = 0; k <= 2 * r; ++k) {
      sum += w[k];
      EXPECT_EQ(w[k], w[2 * r - k]);
    }
    EXPECT_NEAR(sum, 1.0, 1e-6);
    EXPECT_NEAR(w[r + 1] / w[r], std::exp(-0.5 / (sigma * sigma)), 1e-6);
  }
}

}  // namespace
}  // namespace obsfm
