// The GPU SIFT (Vulkan on lavapipe and OpenCL on PoCL on CPU-only
// machines, a real GPU where there is one) against its references, cheapest
// first: the numerics on the device against their C++ build; the first
// octave's Gaussian, DoG and gradient levels against VLFeat's own buffers,
// and its extrema against a scan of VLFeat's DoG; whole images against the
// CPU path (VLFeat as COLMAP runs it): the same keypoints, orientations and
// descriptor bytes in the same order, tiled images included; matches under
// a known homography; two runs; the two backends; a device that fails.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "host/gpu_sift/gpu_sift_extractor.h"
#include "host/kernel_device.h"
#include "host/register_backends.h"
#include "host/testing/first_device.h"
#include "host/testing/lost_device.h"
#include "obsfm/feature/sift.h"
#include "obsfm/feature/sift_plan.h"
#include "obsfm/matching/matcher.h"
#include "sift_numerics.h"
#include "sift_params.h"

extern "C" {
#include <vl/sift.h>
}

namespace obsfm {
namespace {

const ComputeRegistry& Registry() { return host::BuiltRegistry(); }

cv::Mat Brighton(const char* name) {
  return ReadGreyImage(std::string(OBSFM_TEST_DATA_DIR) +
                       "/brighton_beach/images/" + name);
}

struct Features {
  FeatureKeypoints keypoints;
  FeatureDescriptors descriptors;
};

Features Extract(const FeatureExtractor& e, const cv::Mat& grey) {
  Features f;
  e.Extract(grey, &f.keypoints, &f.descriptors);
  return f;
}

// Two feature lists taken in order (the backends keep the CPU path's).
struct Agreement {
  size_t reference = 0, compared = 0;
  size_t within_1e4_px = 0;   // keypoint position
  size_t within_1e5_rad = 0;  // orientation
  size_t within_1e3_rad = 0;
  size_t bytes = 0, identical_bytes = 0, max_byte_diff = 0;
  double Fraction(size_t n) const {
    return reference == 0 ? 1.0 : static_cast<double>(n) / reference;
  }
};

Agreement Compare(const Features& reference, const Features& other) {
  Agreement a;
  a.reference = reference.keypoints.size();
  a.compared = other.keypoints.size();
  const size_t n = std::min(a.reference, a.compared);
  for (size_t i = 0; i < n; ++i) {
    const FeatureKeypoint& r = reference.keypoints[i];
    const FeatureKeypoint& o = other.keypoints[i];
    const double d = std::hypot(r.x - o.x, r.y - o.y) / r.Scale();
    const double angle =
        std::abs(std::remainder(r.Orientation() - o.Orientation(), 2 * M_PI));
    a.within_1e4_px += d <= 1e-4;
    a.within_1e5_rad += angle <= 1e-5;
    a.within_1e3_rad += angle <= 1e-3;
    if (angle > 1e-3) continue;  // another orientation: bytes not comparable
    for (int c = 0; c < 128; ++c) {
      const int diff = std::abs(int(reference.descriptors(i, c)) -
                                int(other.descriptors(i, c)));
      ++a.bytes;
      a.identical_bytes += diff == 0;
      a.max_byte_diff = std::max<size_t>(a.max_byte_diff, diff);
    }
  }
  std::printf(
      "  %zu / %zu features; position %.5f, angle 1e-5 %.5f 1e-3 %.5f, "
      "bytes identical %.6f, max diff %zu\n",
      a.compared, a.reference, a.Fraction(a.within_1e4_px),
      a.Fraction(a.within_1e5_rad), a.Fraction(a.within_1e3_rad),
      a.bytes ? double(a.identical_bytes) / a.bytes : 1.0, a.max_byte_diff);
  return a;
}

// The agreement every GPU backend keeps with the CPU path.
void ExpectSameFeatures(const Agreement& a) {
  EXPECT_EQ(a.compared, a.reference);
  EXPECT_GE(a.Fraction(a.within_1e4_px), 0.999);
  EXPECT_GE(a.Fraction(a.within_1e3_rad), 0.999);
  EXPECT_GE(a.Fraction(a.within_1e5_rad), 0.99);
  EXPECT_GE(double(a.identical_bytes) / a.bytes, 0.999);
  EXPECT_LE(a.max_byte_diff, 1u);
}

class GpuSiftTest : public testing::TestWithParam<ComputeBackend> {
 protected:
  std::unique_ptr<FeatureExtractor> Gpu(
      const SiftExtractionOptions& options = {}) {
    SiftExtractionOptions o = options;
    o.compute = {GetParam(), ""};
    auto e = FeatureExtractor::Create(o, Registry());
    EXPECT_EQ(e->backend(), GetParam());
    return e;
  }

  std::unique_ptr<gpu::KernelDevice> Device() {
    return gpu::FirstKernelDevice(Registry(), GetParam());
  }
};

struct ProbeParams {
  sift_probe_PARAMS
};

// Function f of the sift_probe kernel on `in`, `per_item` outputs an item.
std::vector<float> Probe(gpu::KernelDevice& device, int f,
                         const std::vector<float>& in, int items,
                         int per_item) {
  const std::vector<float> table = gpu::SiftExpnTable();
  const auto a = device.Create(in.size() * sizeof(float));
  const auto b = device.Create(items * per_item * sizeof(float));
  const auto t = device.Create(table.size() * sizeof(float));
  device.Write(a, in.data(), in.size() * sizeof(float));
  device.Write(t, table.data(), table.size() * sizeof(float));
  const ProbeParams p{items, f};
  device.Run(gpu::Kernel::kSiftProbe, {a, b, t}, &p, sizeof(p), items);
  std::vector<float> out(items * per_item);
  device.Read(b, out.data(), out.size() * sizeof(float));
  return out;
}

TEST_P(GpuSiftTest, NumericsOnTheDeviceEqualTheirCppBuild) {
  const auto device = Device();
  ASSERT_TRUE(device);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1, 1), angle(0, 6.3f), expn(0, 26);
  const int n = 4096;
  std::vector<float> pairs(2 * n), angles(n), args(n), squares(n),
      hist(36 * 256);
  for (float& v : pairs) v = u(rng);
  for (float& v : angles) v = angle(rng);
  for (float& v : args) v = expn(rng);
  for (float& v : squares)
    v = std::abs(u(rng)) * std::pow(10.f, -9 * std::abs(u(rng)));
  for (float& v : hist) v = std::abs(u(rng));
  const auto atan2s = Probe(*device, 0, pairs, n, 1);
  const auto roots = Probe(*device, 1, squares, n, 1);
  const auto exps = Probe(*device, 2, args, n, 1);
  const auto sines = Probe(*device, 3, angles, n, 1);
  const auto cosines = Probe(*device, 4, angles, n, 1);
  const auto grads = Probe(*device, 5, pairs, n, 1);
  const auto powers = Probe(*device, 7, pairs, n, 1);
  for (int i = 0; i < n; ++i) {
    const float y = pairs[2 * i], x = pairs[2 * i + 1];
    ASSERT_EQ(atan2s[i], obsfm_fast_atan2(y, x)) << y << " " << x;
    ASSERT_EQ(roots[i], obsfm_fast_sqrt(squares[i])) << squares[i];
    ASSERT_EQ(exps[i], obsfm_fast_expn(args[i])) << args[i];
    ASSERT_EQ(sines[i], obsfm_sin_or_cos(angles[i], false)) << angles[i];
    ASSERT_EQ(cosines[i], obsfm_sin_or_cos(angles[i], true)) << angles[i];
    ASSERT_EQ(grads[i], obsfm_sift_gradient_angle(y, x)) << y << " " << x;
    ASSERT_EQ(powers[i], obsfm_exp2(pairs[i])) << pairs[i];
  }
  const auto peaks = Probe(*device, 6, hist, 256, 5);
  for (int i = 0; i < 256; ++i) {
    float h[36], found[4] = {0, 0, 0, 0};
    std::copy(&hist[36 * i], &hist[36 * i] + 36, h);
    const int count = obsfm_sift_orientation_peaks(h, found);
    ASSERT_EQ(peaks[5 * i + 4], count) << i;
    for (int k = 0; k < count; ++k) ASSERT_EQ(peaks[5 * i + k], found[k]);
  }
}

// Pixels where two float images differ.
int Differences(const cv::Mat& a, const cv::Mat& b) {
  int n = 0;
  for (size_t i = 0; i < a.total() * a.channels(); ++i) {
    n += a.ptr<float>()[i] != b.ptr<float>()[i];
  }
  return n;
}

TEST_P(GpuSiftTest, FirstOctaveIsVlfeatsBitForBit) {
  SiftExtractionOptions options;
  const auto gpu = Gpu(options);
  for (const cv::Rect crop :
       {cv::Rect(100, 80, 320, 240), cv::Rect(3, 7, 201, 157)}) {
    const cv::Mat grey = Brighton("DJI_0018.JPG")(crop).clone();
    const gpu::SiftFirstOctave octave = gpu::BuildFirstOctave(*gpu, grey);
    std::vector<float> table = SiftPixelTable();
    cv::Mat image;
    cv::LUT(grey, cv::Mat(1, 256, CV_32F, table.data()), image);
    VlSiftFilt* f = vl_sift_new(grey.cols, grey.rows, 4, 3, -1);
    vl_sift_set_peak_thresh(f, options.peak_threshold);
    vl_sift_process_first_octave(f, image.ptr<float>());
    const int w = vl_sift_get_octave_width(f);
    const int h = vl_sift_get_octave_height(f);
    for (int s = -1; s <= 4; ++s) {
      const cv::Mat level(h, w, CV_32F, vl_sift_get_octave(f, s));
      EXPECT_EQ(Differences(octave.gauss[s + 1], level), 0) << "gauss " << s;
    }
    vl_sift_detect(f);
    const float* dog = f->dog;
    for (int s = -1; s <= 3; ++s) {
      const cv::Mat level(h, w, CV_32F,
                          const_cast<float*>(dog) + (s + 1) * w * h);
      EXPECT_EQ(Differences(octave.dog[s + 1], level), 0) << "dog " << s;
    }
    // Extrema: VLFeat's rule (>= 0.8 tp, strict against 26 neighbours) on
    // its own DoG, in its scan order.
    std::vector<cv::Vec3i> expected;
    const double tp = 0.8 * options.peak_threshold;
    for (int s = 0; s <= 2; ++s) {
      for (int y = 1; y < h - 1; ++y) {
        for (int x = 1; x < w - 1; ++x) {
          const float* c = dog + (s + 1) * w * h + y * w + x;
          bool is_max = *c >= tp, is_min = *c <= -tp;
          for (int ds = -1; ds <= 1; ++ds) {
            for (int dy = -1; dy <= 1; ++dy) {
              for (int dx = -1; dx <= 1; ++dx) {
                if (!ds && !dy && !dx) continue;
                const float v = c[ds * w * h + dy * w + dx];
                is_max = is_max && *c > v;
                is_min = is_min && *c < v;
              }
            }
          }
          if (is_max || is_min) expected.emplace_back(s, y, x);
        }
      }
    }
    EXPECT_GT(expected.size(), 100u);
    EXPECT_EQ(octave.candidates, expected);
    // Gradients: VLFeat computes them for its first orientation.
    double angles[4];
    ASSERT_GT(vl_sift_get_nkeypoints(f), 0);
    vl_sift_calc_keypoint_orientations(f, angles, vl_sift_get_keypoints(f));
    for (int s = 0; s < 3; ++s) {
      const cv::Mat level(h, w, CV_32FC2, f->grad + 2 * s * w * h);
      EXPECT_EQ(Differences(octave.grad[s], level), 0) << "grad " << s;
    }
    vl_sift_delete(f);
  }
}

TEST_P(GpuSiftTest, ImagesGiveTheCpuPathsFeatures) {
  const cv::Mat full = Brighton("DJI_0018.JPG");
  // A crop, the whole image (first octave 1280 x 720: tiled), and another
  // image with an odd size; then with a budget that drops the finer levels
  // (the GPU stops detecting once the budget is passed).
  const cv::Mat odd = Brighton("DJI_0025.JPG")(cv::Rect(1, 2, 517, 301));
  for (const int budget : {8192, 700}) {
    SiftExtractionOptions options;
    options.max_num_features = budget;
    const auto gpu = Gpu(options);
    const auto cpu = CreateVlfeatSiftExtractor(options);
    for (const cv::Mat& grey :
         {cv::Mat(full(cv::Rect(100, 80, 320, 240))), full, odd}) {
      const cv::Mat image = grey.clone();
      std::printf("%s %dx%d, budget %d\n", BackendName(GetParam()).c_str(),
                  image.cols, image.rows, budget);
      ExpectSameFeatures(Compare(Extract(*cpu, image), Extract(*gpu, image)));
    }
  }
}

// Matches (COLMAP's rule, obsfm's matcher) that agree with the homography.
int CorrectMatches(const FeatureExtractor& e, const cv::Mat& a,
                   const cv::Mat& b, const cv::Mat& h) {
  const Features fa = Extract(e, a), fb = Extract(e, b);
  const FeatureMatches matches =
      FeatureMatcher::Create({})->Match(fa.descriptors, fb.descriptors);
  int correct = 0;
  for (const FeatureMatch& m : matches) {
    const FeatureKeypoint& p = fa.keypoints[m.idx1];
    const FeatureKeypoint& q = fb.keypoints[m.idx2];
    const cv::Mat x = h * (cv::Mat_<double>(3, 1) << p.x - 0.5, p.y - 0.5, 1);
    const double u = x.at<double>(0) / x.at<double>(2) + 0.5;
    const double v = x.at<double>(1) / x.at<double>(2) + 0.5;
    correct += std::hypot(u - q.x, v - q.y) < 3.0;
  }
  return correct;
}

TEST_P(GpuSiftTest, CorrectMatchesUnderAHomographyAsTheCpuPaths) {
  const cv::Mat grey = Brighton("DJI_0018.JPG");
  const cv::Mat h =
      (cv::Mat_<double>(3, 3) << 0.9, 0.15, 30, -0.1, 0.95, 20, 1e-4, 5e-5, 1);
  cv::Mat warped;
  cv::warpPerspective(grey, warped, h, grey.size(), cv::INTER_LINEAR);
  const int cpu =
      CorrectMatches(*CreateVlfeatSiftExtractor({}), grey, warped, h);
  const int gpu = CorrectMatches(*Gpu(), grey, warped, h);
  std::printf("correct matches: cpu %d, %s %d\n", cpu,
              BackendName(GetParam()).c_str(), gpu);
  EXPECT_GT(cpu, 1000);
  EXPECT_GE(gpu, 0.99 * cpu);
}

TEST_P(GpuSiftTest, TwoRunsGiveTheSameBytes) {
  const auto gpu = Gpu();
  const cv::Mat grey = Brighton("DJI_0025.JPG");
  const Features a = Extract(*gpu, grey), b = Extract(*gpu, grey);
  ASSERT_EQ(a.keypoints.size(), b.keypoints.size());
  EXPECT_EQ(std::memcmp(a.keypoints.data(), b.keypoints.data(),
                        a.keypoints.size() * sizeof(FeatureKeypoint)),
            0);
  EXPECT_TRUE(a.descriptors == b.descriptors);
}

// Only the levels the budget keeps are described, from the level the last
// image of the same size kept on: images of unlike content in turn make
// the guess wrong in every way (too fine, too coarse, another octave), and
// each image's features are those of a first image exactly.
TEST_P(GpuSiftTest, DescribedLevelsFollowTheBudgetWhateverTheGuess) {
  std::vector<cv::Mat> images;
  for (const char* name : {"DJI_0018.JPG", "DJI_0030.JPG", "DJI_0024.JPG"}) {
    const cv::Mat grey = Brighton(name);
    for (const cv::Rect crop :
         {cv::Rect(0, 0, 320, 180), cv::Rect(320, 180, 320, 180)}) {
      images.push_back(grey(crop).clone());
    }
  }
  for (const int budget : {40, 150, 400}) {
    SCOPED_TRACE(budget);
    SiftExtractionOptions options;
    options.max_num_features = budget;
    options.tile_size = 128;
    const auto in_turn = Gpu(options);
    for (const cv::Mat& image : images) {
      const Features first = Extract(*Gpu(options), image);
      const Features after = Extract(*in_turn, image);
      ASSERT_GT(first.keypoints.size(), 20u);
      ASSERT_EQ(first.keypoints.size(), after.keypoints.size());
      EXPECT_EQ(std::memcmp(first.keypoints.data(), after.keypoints.data(),
                            first.keypoints.size() * sizeof(FeatureKeypoint)),
                0);
      EXPECT_TRUE(first.descriptors == after.descriptors);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, GpuSiftTest,
                         testing::Values(ComputeBackend::kVulkan,
                                         ComputeBackend::kOpenCl),
                         [](const auto& info) {
                           return BackendName(info.param);
                         });

TEST(GpuSift, VulkanAndOpenClAgreeOnTheSameDeviceClass) {
  const auto vulkan_devices =
      Registry().Inventory().DevicesOf(ComputeBackend::kVulkan);
  const auto opencl_devices =
      Registry().Inventory().DevicesOf(ComputeBackend::kOpenCl);
  ASSERT_FALSE(vulkan_devices.empty());
  ASSERT_FALSE(opencl_devices.empty());
  if (vulkan_devices.front().gpu != opencl_devices.front().gpu) {
    GTEST_SKIP() << "the first Vulkan and OpenCL devices differ in kind";
  }
  auto make = [](ComputeBackend b) {
    SiftExtractionOptions o;
    o.compute = {b, ""};
    return FeatureExtractor::Create(o, Registry());
  };
  const cv::Mat grey = Brighton("DJI_0018.JPG");
  const Features v = Extract(*make(ComputeBackend::kVulkan), grey);
  const Features c = Extract(*make(ComputeBackend::kOpenCl), grey);
  const Agreement a = Compare(v, c);
  EXPECT_EQ(a.compared, a.reference);
  EXPECT_EQ(a.within_1e4_px, a.reference);
  EXPECT_EQ(a.within_1e5_rad, a.reference);
  EXPECT_EQ(a.identical_bytes, a.bytes);
}

// A device that fails every submission, as a lost device would.
TEST(GpuSift, AFailingDeviceGivesTheCpuFeaturesForThatImage) {
  const auto gpu =
      gpu::CreateGpuSiftExtractor(std::make_unique<gpu::LostDevice>(), {});
  const cv::Mat grey =
      Brighton("DJI_0018.JPG")(cv::Rect(0, 0, 320, 240)).clone();
  Features f;
  EXPECT_EQ(gpu->Extract(grey, &f.keypoints, &f.descriptors),
            ComputeBackend::kCpu);
  const Features cpu = Extract(*CreateVlfeatSiftExtractor({}), grey);
  ASSERT_EQ(f.keypoints.size(), cpu.keypoints.size());
  EXPECT_TRUE(f.descriptors == cpu.descriptors);
}

TEST(GpuSift, UnsupportedOptionsAreRefused) {
  SiftExtractionOptions o;
  o.first_octave = 1;
  EXPECT_THROW(
      gpu::CreateGpuSiftExtractor(std::make_unique<gpu::LostDevice>(), o),
      std::invalid_argument);
}

TEST(GpuSift, AutoTakesAGpuOnlyWhenThereIsOne) {
  SiftExtractionOptions o;
  o.compute = {ComputeBackend::kAuto, ""};
  const auto e = FeatureExtractor::Create(o, Registry());
  const ComputeInventory& inventory = Registry().Inventory();
  const bool gpu = inventory.BestGpu(ComputeBackend::kVulkan) ||
                   inventory.BestGpu(ComputeBackend::kOpenCl);
  if (gpu) {
    EXPECT_NE(e->backend(), ComputeBackend::kCpu);
  } else {
    EXPECT_EQ(e->backend(), ComputeBackend::kCpu);
  }
}

// Without a GPU, auto takes the CPU path at every size, PoCL present or
// not (the native vectorised path is faster than the kernels under PoCL,
// tools/bench/bench_sift).
TEST(GpuSift, AutoWithoutAGpuTakesTheCpuPathAtEverySize) {
  const ComputeInventory& inventory = Registry().Inventory();
  if (inventory.BestGpu(ComputeBackend::kVulkan) ||
      inventory.BestGpu(ComputeBackend::kOpenCl)) {
    GTEST_SKIP() << "this machine has a GPU: auto takes it";
  }
  ASSERT_FALSE(inventory.DevicesOf(ComputeBackend::kOpenCl).empty());
  SiftExtractionOptions o;
  o.compute = {ComputeBackend::kAuto, ""};
  const auto e = FeatureExtractor::Create(o, Registry());
  EXPECT_EQ(e->backend(), ComputeBackend::kCpu);
  const cv::Mat small = Brighton("DJI_0018.JPG");
  cv::Mat large;
  cv::resize(small, large, cv::Size(1800, 1013), 0, 0, cv::INTER_CUBIC);
  Features f;
  EXPECT_EQ(e->Extract(small, &f.keypoints, &f.descriptors),
            ComputeBackend::kCpu);
  EXPECT_EQ(e->Extract(large, &f.keypoints, &f.descriptors),
            ComputeBackend::kCpu);
}

}  // namespace
}  // namespace obsfm
