// The GPU matcher (Vulkan on lavapipe and OpenCL on PoCL on CPU-only
// machines, a real GPU where there is one) against the CPU brute force,
// pair by pair: identical match lists on real (Brighton) and synthetic
// pairs of 2k, 8k and 16k features, guided and unguided, equal candidates,
// batches with images kept on the device, 40k x 40k in one pair, the
// Vulkan kernel with and without the integer dot product, and a device
// that fails.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <random>

#include "host/gpu_match/gpu_feature_matcher.h"
#include "host/register_backends.h"
#include "host/testing/first_device.h"
#include "host/testing/lost_device.h"
#include "obsfm/feature/sift.h"
#include "obsfm/matching/matcher.h"
#include "obsfm/testing/synthetic_descriptors.h"

namespace obsfm {
namespace {

const ComputeRegistry& Registry() { return host::BuiltRegistry(); }

MatchingOptions CpuBruteForce() {
  MatchingOptions o;
  o.compute = {ComputeBackend::kCpu, ""};
  o.flann_min_features = 0;
  return o;
}

class GpuMatchTest : public testing::TestWithParam<ComputeBackend> {
 protected:
  // Lavapipe runs this kernel about 10x slower than PoCL on the same CPU
  // (tools/bench/bench_matching): there the largest sets are matched
  // through PoCL and a GPU only; the SPIR-V is the same on every Vulkan
  // device.
  bool SoftwareVulkan() const {
    if (GetParam() != ComputeBackend::kVulkan) return false;
    const auto devices = Registry().Inventory().DevicesOf(GetParam());
    return !devices.empty() && !devices.front().gpu;
  }
  std::unique_ptr<FeatureMatcher> Gpu(MatchingOptions options = {}) {
    auto device = gpu::FirstKernelDevice(Registry(), GetParam());
    EXPECT_TRUE(device) << "no " << BackendName(GetParam()) << " device";
    if (!device) return nullptr;
    return gpu::CreateGpuFeatureMatcher(std::move(device), options);
  }
  const std::unique_ptr<FeatureMatcher> cpu_ =
      FeatureMatcher::Create(CpuBruteForce());
};

TEST_P(GpuMatchTest, SyntheticPairsGiveTheCpuMatches) {
  const auto gpu = Gpu();
  ASSERT_TRUE(gpu);
  const std::vector<int> sizes = SoftwareVulkan()
                                     ? std::vector<int>{2048, 8192}
                                     : std::vector<int>{2048, 8192, 16384};
  for (const int n : sizes) {
    const auto [a, b] = SyntheticDescriptorPair(n, n);
    const FeatureMatches expected = cpu_->Match(a, b);
    // Most of the copies are found: the comparison is of real matches.
    EXPECT_GT(expected.size(), static_cast<size_t>(0.4 * n)) << n;
    EXPECT_EQ(gpu->Match(a, b), expected) << n << " features";
  }
}

TEST_P(GpuMatchTest, BrightonPairGivesTheCpuMatches) {
  const auto sift = CreateVlfeatSiftExtractor({});
  FeatureDescriptors d[2];
  const char* names[2] = {"DJI_0018.JPG", "DJI_0019.JPG"};
  for (int k = 0; k < 2; ++k) {
    FeatureKeypoints keypoints;
    sift->Extract(ReadGreyImage(std::string(OBSFM_TEST_DATA_DIR) +
                                "/brighton_beach/images/" + names[k]),
                  &keypoints, &d[k]);
  }
  const FeatureMatches expected = cpu_->Match(d[0], d[1]);
  EXPECT_GT(expected.size(), 100u);
  const auto gpu = Gpu();
  ASSERT_TRUE(gpu);
  EXPECT_EQ(gpu->Match(d[0], d[1]), expected);
  EXPECT_EQ(gpu->Match(d[1], d[0]), cpu_->Match(d[1], d[0]));
}

// A guide whose band holds a part of the candidates, the same part on
// every backend.
TEST_P(GpuMatchTest, GuidedMatchesAreTheCpus) {
  const auto [a, b] = SyntheticDescriptorPair(3000, 7);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  EpipolarGuide guide;
  guide.E = Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.2, 1, 0.1).normalized())
                .toRotationMatrix();
  Eigen::Matrix3d tx;
  tx << 0, -0.1, 0.2, 0.1, 0, -0.97, -0.2, 0.97, 0;
  guide.E = tx * guide.E;
  for (int i = 0; i < 3000; ++i) {
    guide.points1.emplace_back(u(rng), u(rng));
    guide.points2.emplace_back(u(rng), u(rng));
  }
  guide.max_distance = 0.2;
  const FeatureMatches expected = cpu_->Match(a, b, &guide);
  const FeatureMatches unguided = cpu_->Match(a, b);
  EXPECT_GT(expected.size(), 50u);
  EXPECT_LT(expected.size(), unguided.size() * 0.8);
  const auto gpu = Gpu();
  ASSERT_TRUE(gpu);
  EXPECT_EQ(gpu->Match(a, b, &guide), expected);
}

// Equal candidates: a query with two equal best candidates fails the
// ratio test (COLMAP's >=), so which one is "best" (the lower index, on
// every backend: TwoNearest) never shows in the matches; the pair's other
// matches stay.
TEST_P(GpuMatchTest, EqualCandidatesFailTheRatioTest) {
  auto [a, b] = SyntheticDescriptorPair(300, 11, 1.0, 0.0f);
  b.row(250) = a.row(3);
  b.row(17) = a.row(3);
  const FeatureMatches expected = cpu_->Match(a, b);
  EXPECT_GT(expected.size(), 250u);
  for (const FeatureMatch& m : expected) EXPECT_NE(m.idx1, 3u);
  const auto gpu = Gpu();
  ASSERT_TRUE(gpu);
  EXPECT_EQ(gpu->Match(a, b), expected);
  EXPECT_EQ(gpu->Match(b, a), cpu_->Match(b, a));
}

// A batch with images named by keys (kept on the device from one batch to
// the next), an image without features and unkeyed pairs: each pair's
// matches as alone on the CPU.
TEST_P(GpuMatchTest, BatchesGiveEachPairsMatches) {
  std::vector<FeatureDescriptors> images;
  for (int k = 0; k < 4; ++k) {
    const auto [a, b] = SyntheticDescriptorPair(200 + 150 * k, 20 + k);
    images.push_back(a);
    images.push_back(b);
  }
  images.emplace_back(0, 128);
  const auto gpu = Gpu();
  ASSERT_TRUE(gpu);
  for (int round = 0; round < 2; ++round) {
    std::vector<FeatureMatcher::Task> tasks;
    std::vector<FeatureMatches> expected;
    for (int i = 0; i < 9; ++i) {
      for (int j = i + 1; j < 9; j += 1 + round) {
        const int64_t key = round == 1 && j % 2 ? -1 : 0;
        tasks.push_back({key < 0 ? -1 : i, key < 0 ? -1 : j, &images[i],
                         &images[j], nullptr});
        expected.push_back(cpu_->Match(images[i], images[j]));
      }
    }
    EXPECT_EQ(gpu->MatchBatch(tasks), expected) << "round " << round;
  }
}

// 40k x 40k (40k x 1k on lavapipe: 8 minutes otherwise).
TEST_P(GpuMatchTest, FortyThousandFeaturesInOnePair) {
  auto [a, b] = SyntheticDescriptorPair(40000, 40);
  if (SoftwareVulkan()) b = FeatureDescriptors(b.topRows(1000));
  const FeatureMatches expected = cpu_->Match(a, b);
  EXPECT_GT(expected.size(), 0.4 * b.rows());
  const auto gpu = Gpu();
  ASSERT_TRUE(gpu);
  EXPECT_EQ(gpu->Match(a, b), expected);
  // Partials, not the 6.4 GB of a 40k x 40k matrix.
  EXPECT_LT(gpu::GpuMatcherDevice(*gpu)->peak_bytes(), 64u << 20);
}

INSTANTIATE_TEST_SUITE_P(Backends, GpuMatchTest,
                         testing::Values(ComputeBackend::kVulkan,
                                         ComputeBackend::kOpenCl),
                         [](const auto& info) {
                           return BackendName(info.param);
                         });

// Both forms of the Vulkan matching kernel give the CPU brute force's
// matches: bytes multiplied one by one, and four at a time by OpUDot
// (VK_KHR_shader_integer_dot_product; lavapipe has it, emulated, so only
// OBSFM_VK_INTEGER_DOT=1 makes it take that form there).
TEST(GpuMatch, VulkanWithAndWithoutTheIntegerDotProductGivesTheCpuMatches) {
  if (Registry().Inventory().DevicesOf(ComputeBackend::kVulkan).empty()) {
    GTEST_SKIP() << "no Vulkan device";
  }
  const auto [a, b] = SyntheticDescriptorPair(3000, 2200);
  const FeatureMatches expected =
      FeatureMatcher::Create(CpuBruteForce())->Match(a, b);
  EXPECT_GT(expected.size(), 800u);
  for (const bool dot : {true, false}) {
    setenv("OBSFM_VK_INTEGER_DOT", dot ? "1" : "0", 1);
    auto device = gpu::FirstKernelDevice(Registry(), ComputeBackend::kVulkan);
    unsetenv("OBSFM_VK_INTEGER_DOT");
    ASSERT_TRUE(device);
    if (dot && !device->integer_dot_product()) {
      GTEST_SKIP() << device->name() << " lacks the integer dot product";
    }
    EXPECT_EQ(device->integer_dot_product(), dot);
    const auto gpu = gpu::CreateGpuFeatureMatcher(std::move(device), {});
    EXPECT_EQ(gpu->Match(a, b), expected) << "integer dot product " << dot;
    EXPECT_EQ(gpu->Match(b, a),
              FeatureMatcher::Create(CpuBruteForce())->Match(b, a));
  }
}

TEST(GpuMatch, AFailingDeviceGivesTheCpuMatches) {
  const auto [a, b] = SyntheticDescriptorPair(1000, 5);
  const auto gpu =
      gpu::CreateGpuFeatureMatcher(std::make_unique<gpu::LostDevice>(), {});
  EXPECT_EQ(gpu->Match(a, b),
            FeatureMatcher::Create(CpuBruteForce())->Match(a, b));
}

TEST(GpuMatch, TheRegistryServesEachBackend) {
  for (const ComputeBackend backend :
       {ComputeBackend::kVulkan, ComputeBackend::kOpenCl}) {
    MatchingOptions o;
    o.compute = {backend, ""};
    const auto m = Registry().Create<FeatureMatcher, MatchingOptions>(
        o.compute, "matching", o,
        [](const MatchingOptions&) -> std::unique_ptr<FeatureMatcher> {
          return nullptr;
        });
    ASSERT_TRUE(m) << BackendName(backend);
    EXPECT_EQ(m->backend(), backend);
    EXPECT_GT(m->batch_size(), 1);
  }
}

}  // namespace
}  // namespace obsfm
