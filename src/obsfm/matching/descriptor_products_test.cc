#include "obsfm/matching/descriptor_products.h"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "obsfm/matching/matcher.h"
#include "obsfm/matching/two_nearest.h"
#include "obsfm/testing/synthetic_descriptors.h"

namespace obsfm {
namespace {

FeatureDescriptors RandomBytes(int n, std::mt19937& rng) {
  // Whole byte range, the extremes often: the VNNI kernel's sign shift and
  // correction are tested at both ends.
  std::uniform_int_distribution<int> byte(0, 255), pick(0, 9);
  FeatureDescriptors d(n, 128);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 128; ++k) {
      const int p = pick(rng);
      d(i, k) = p == 0 ? 0 : p == 1 ? 255 : byte(rng);
    }
  }
  return d;
}

int64_t IntegerDot(const FeatureDescriptors& a, int i,
                   const FeatureDescriptors& b, int j) {
  int64_t sum = 0;
  for (int k = 0; k < 128; ++k) sum += int64_t{a(i, k)} * b(j, k);
  return sum;
}

// Every kernel, the one every CPU runs first: a CPU without VNNI (which
// this project's machines have) tests BLAS, then reads as skipped.
std::vector<DotKernel> KernelsUnderTest() {
  return {DotKernel::kBlas, DotKernel::kAvx512Vnni};
}

TEST(DescriptorProducts, EveryKernelGivesTheExactIntegerProducts) {
  std::mt19937 rng(5);
  std::string missing;
  for (const DotKernel kernel : KernelsUnderTest()) {
    if (!DotKernelSupported(kernel)) {
      missing = DotKernelName(kernel);
      continue;
    }
    for (const auto [n1, n2, start] : {std::tuple{1, 1, 0},
                                       {13, 33, 0},
                                       {37, 100, 5},
                                       {100, 17, 61},
                                       {30, 64, 12}}) {
      const FeatureDescriptors a = RandomBytes(n1, rng);
      const FeatureDescriptors b = RandomBytes(n2, rng);
      const DescriptorProducts products(b, kernel);
      ASSERT_EQ(products.kernel(), kernel);
      ASSERT_GE(products.stride(), n2);
      std::vector<float> block;
      const int count = n1 - start;
      products.Compute(a, start, count, &block);
      for (int r = 0; r < count; ++r) {
        for (int j = 0; j < n2; ++j) {
          ASSERT_EQ(block[r * products.stride() + j],
                    static_cast<float>(IntegerDot(a, start + r, b, j)))
              << DotKernelName(kernel) << " " << n1 << "x" << n2 << " (" << r
              << ", " << j << ")";
        }
      }
    }
  }
  if (!missing.empty()) GTEST_SKIP() << missing << " not on this CPU";
}

TEST(DescriptorProducts, QueryRowsOutOfRangeAreRefused) {
  std::mt19937 rng(1);
  const FeatureDescriptors a = RandomBytes(4, rng);
  const DescriptorProducts products(a, DotKernel::kBlas);
  std::vector<float> block;
  EXPECT_THROW(products.Compute(a, 2, 3, &block), std::out_of_range);
  EXPECT_NO_THROW(products.Compute(a, 4, 0, &block));
}

// The matcher's matches with each kernel are those of a plain loop over
// the integer products with TwoNearest::Add, the rule of every backend.
TEST(DescriptorProducts, MatchesOfEveryKernelAreThoseOfThePlainLoop) {
  std::string missing;
  for (const unsigned seed : {3u, 4u}) {
    auto [a, b] = SyntheticDescriptorPair(900 + 37 * seed, seed);
    // Repeated descriptors: equal products, the lower index must win.
    b.row(11) = b.row(5);
    a.row(20) = a.row(2);
    MatchingOptions options;
    std::vector<TwoNearest> rows(a.rows()), cols(b.rows());
    for (int i = 0; i < a.rows(); ++i) {
      for (int j = 0; j < b.rows(); ++j) {
        const float d = static_cast<float>(IntegerDot(a, i, b, j));
        rows[i].Add(d, j);
        cols[j].Add(d, i);
      }
    }
    const FeatureMatches expected = MatchesFromNeighbours(options, rows, cols);
    ASSERT_GT(expected.size(), 100u);
    for (const DotKernel kernel : KernelsUnderTest()) {
      if (!DotKernelSupported(kernel)) {
        missing = DotKernelName(kernel);
        continue;
      }
      options.dot_kernel = kernel;
      EXPECT_EQ(FeatureMatcher::Create(options)->Match(a, b), expected)
          << DotKernelName(kernel) << " seed " << seed;
    }
  }
  if (!missing.empty()) GTEST_SKIP() << missing << " not on this CPU";
}

}  // namespace
}  // namespace obsfm
