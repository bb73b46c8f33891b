// Descriptor matching throughput of every backend on the same pairs:
//   obsfm_bench_matching [--image IMAGE] [--sizes 4096,8192,16384]
//     [--pairs 8] [--threads 1]
//     [--backends opencv,flann,cpu,cpu-blas,vulkan,opencl]
// Pairs: the image and warped copies (SIFT, the first n features of each) or,
// without --image, synthetic descriptor pairs (half of them noisy copies). Each
// backend matches `pairs` pairs; GPU backends as one batch (MatchBatch) of
// distinct images, the CPU paths (cpu: the fastest dot-product kernel of this
// CPU, cpu-blas: OpenBLAS's float GEMM) pair by pair on --threads threads.
// Matches are compared with the CPU brute force. Each line gives the dot
// products a second (n1 x n2 x 128 multiply-adds a pair) and, for the CPU
// kernels, their share of this CPU's peak for that kernel's instruction,
// measured by a loop of independent multiply-adds in registers on one core,
// times the threads.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <opencv2/core/eigen.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "host/gpu_match/gpu_feature_matcher.h"
#include "host/register_backends.h"
#include "obsfm/feature/sift.h"
#include "obsfm/matching/matcher.h"
#include "obsfm/testing/synthetic_descriptors.h"
#include "obsfm/util/threading.h"
#include "obsfm/util/timer.h"
#include "tools/bench/cpu_peak.h"

namespace obsfm {
namespace {

struct PairSet {
  std::vector<FeatureDescriptors> first, second;
};

// OpenCV's brute force (L2 on float descriptors, two neighbours both ways)
// with the same ratio and mutual rule: a peer for speed, not for matches.
size_t OpenCvMatch(const FeatureDescriptors& a, const FeatureDescriptors& b) {
  cv::Mat fa, fb;
  cv::eigen2cv(Eigen::MatrixXf(a.cast<float>()), fa);
  cv::eigen2cv(Eigen::MatrixXf(b.cast<float>()), fb);
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> forward, backward;
  matcher.knnMatch(fa, fb, forward, 2);
  matcher.knnMatch(fb, fa, backward, 2);
  size_t n = 0;
  for (const auto& f : forward) {
    if (f.size() < 2 || f[0].distance >= 0.8f * f[1].distance) continue;
    const auto& r = backward[f[0].trainIdx];
    n += r.size() == 2 && r[0].trainIdx == f[0].queryIdx &&
         r[0].distance < 0.8f * r[1].distance;
  }
  return n;
}

// Pairs of the first n features of each image, from one extraction with
// the most features asked for.
PairSet FirstFeatures(const PairSet& all, int n) {
  PairSet set;
  for (size_t k = 0; k < all.first.size(); ++k) {
    set.first.push_back(
        all.first[k].topRows(std::min<Eigen::Index>(n, all.first[k].rows())));
    set.second.push_back(
        all.second[k].topRows(std::min<Eigen::Index>(n, all.second[k].rows())));
  }
  return set;
}

PairSet SiftPairs(const std::string& path, int n, int pairs) {
  const cv::Mat grey = ReadGreyImage(path);
  if (grey.empty()) throw std::runtime_error(path + ": not a readable image");
  SiftExtractionOptions o;
  o.max_num_features = n;
  const auto sift = FeatureExtractor::Create(o);
  PairSet set;
  for (int k = 0; k < pairs; ++k) {
    const double a = 0.02 * k;
    const cv::Mat h = (cv::Mat_<double>(3, 3) << 0.95 + a, 0.1, 100, -0.08,
                       0.97, 60 + 10 * k, 1e-5, 5e-6, 1);
    cv::Mat warped;
    cv::warpPerspective(grey, warped, h, grey.size());
    FeatureKeypoints keypoints;
    FeatureDescriptors d1, d2;
    sift->Extract(grey, &keypoints, &d1);
    sift->Extract(warped, &keypoints, &d2);
    set.first.push_back(std::move(d1));
    set.second.push_back(std::move(d2));
  }
  return set;
}

PairSet SyntheticPairs(int n, int pairs) {
  PairSet set;
  for (int k = 0; k < pairs; ++k) {
    auto [a, b] = SyntheticDescriptorPair(n, 100 + k);
    set.first.push_back(std::move(a));
    set.second.push_back(std::move(b));
  }
  return set;
}

struct Peaks {
  double vnni = 0, fma = 0;  // multiply-adds a second, one core
};

// The CPU peak of the kernel a backend runs (0: none measured).
double PeakFor(const std::string& name, const Peaks& peaks) {
  if (name == "cpu-blas") return peaks.fma;
  if (name == "cpu") {
    return DotKernelSupported(DotKernel::kAvx512Vnni) ? peaks.vnni : peaks.fma;
  }
  return 0;
}

bool IsCpu(const std::string& name) {
  return name == "cpu" || name == "cpu-blas" || name == "flann";
}

std::unique_ptr<FeatureMatcher> MatcherFor(const std::string& name) {
  MatchingOptions o;
  if (name == "flann") {
    o.compute = {ComputeBackend::kCpu, ""};
    o.flann_min_features = 1;
  } else if (name == "cpu" || name == "cpu-blas") {
    o.compute = {ComputeBackend::kCpu, ""};
    o.flann_min_features = 0;
    o.dot_kernel = name == "cpu" ? DotKernel::kAuto : DotKernel::kBlas;
  } else {
    o.compute = {ParseBackend(name), ""};
  }
  return ComputeRegistry::Default().Create<FeatureMatcher, MatchingOptions>(
      o.compute, "matching", o,
      [](const MatchingOptions& cpu) { return FeatureMatcher::Create(cpu); });
}

void Bench(const PairSet& set, const std::vector<std::string>& backends,
           int threads, const Peaks& peaks) {
  const int pairs = static_cast<int>(set.first.size());
  const auto reference = MatcherFor("cpu");
  std::vector<FeatureMatches> expected;
  for (int k = 0; k < pairs; ++k) {
    expected.push_back(reference->Match(set.first[k], set.second[k]));
  }
  for (const std::string& name : backends) {
    Timer timer;
    size_t matches = 0, identical = 0;
    if (name == "opencv") {
      for (int k = 0; k < pairs; ++k)
        matches += OpenCvMatch(set.first[k], set.second[k]);
    } else {
      const auto matcher = MatcherFor(name);
      // Warm-up (pipelines, program cache) outside the timing.
      matcher->Match(set.first[0].topRows(64), set.second[0].topRows(64));
      timer = Timer();
      std::vector<FeatureMatcher::Task> tasks;
      for (int k = 0; k < pairs; ++k) {
        tasks.push_back(
            {2 * k, 2 * k + 1, &set.first[k], &set.second[k], nullptr});
      }
      std::vector<FeatureMatches> results(pairs);
      if (IsCpu(name)) {
        ParallelFor(pairs, threads, [&](size_t begin, size_t end) {
          for (size_t k = begin; k < end; ++k) {
            results[k] = matcher->MatchBatch({tasks[k]}).at(0);
          }
        });
      } else {
        results = matcher->MatchBatch(tasks);
      }
      for (int k = 0; k < pairs; ++k) {
        matches += results[k].size();
        identical += results[k] == expected[k];
      }
    }
    const double s = timer.ElapsedSeconds();
    double macs = 0;
    for (int k = 0; k < pairs; ++k) {
      macs += 128.0 * set.first[k].rows() * set.second[k].rows();
    }
    const double peak = PeakFor(name, peaks) * (IsCpu(name) ? threads : 1);
    fmt::print(
        "  {:>8}: {:7.3f} s, {:8.2f} pairs/s, {:7.1f} G products/s{}, {} "
        "matches{}\n",
        name, s, pairs / s, macs / s / 1e9,
        peak > 0 ? fmt::format(" ({:.0f} % of peak)", 100 * macs / s / peak)
                 : "",
        matches,
        name == "opencv"
            ? ""
            : fmt::format(", {}/{} pairs identical to cpu", identical, pairs));
  }
}

}  // namespace
}  // namespace obsfm

int main(int argc, char** argv) {
  using namespace obsfm;
  CLI::App app("descriptor matching throughput by backend");
  std::string image;
  std::vector<int> sizes = {4096, 8192, 16384};
  int pairs = 8;
  int threads = 1;
  std::vector<std::string> backends = {"opencv",   "flann",  "cpu",
                                       "cpu-blas", "vulkan", "opencl"};
  app.add_option("--image", image, "SIFT of this image and warped copies");
  app.add_option("--sizes", sizes, "features an image")->delimiter(',');
  app.add_option("--pairs", pairs, "pairs a measurement");
  app.add_option("--threads", threads, "threads of the CPU backends")
      ->check(CLI::PositiveNumber);
  app.add_option("--backends", backends)->delimiter(',');
  CLI11_PARSE(app, argc, argv);
  UseOneBlasThreadPerCaller();  // as the obsfm program
  Peaks peaks;
  if (DotKernelSupported(DotKernel::kAvx512Vnni)) peaks.vnni = VnniPeak();
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    peaks.fma = FmaPeak();
  }
  fmt::print(
      "peak multiply-adds of one core (register loop): int8 VNNI {:.1f} G/s, "
      "fp32 FMA {:.1f} G/s; CPU backends on {} thread(s)\n",
      peaks.vnni / 1e9, peaks.fma / 1e9, threads);
  host::RegisterComputeBackends(ComputeRegistry::Default());
  const PairSet sift =
      image.empty()
          ? PairSet()
          : SiftPairs(image, *std::max_element(sizes.begin(), sizes.end()),
                      pairs);
  for (const int n : sizes) {
    const PairSet set =
        image.empty() ? SyntheticPairs(n, pairs) : FirstFeatures(sift, n);
    fmt::print("{} pairs of {} x {} features ({}):\n", pairs,
               set.first[0].rows(), set.second[0].rows(),
               image.empty() ? "synthetic" : image);
    Bench(set, backends, threads, peaks);
  }
  return 0;
}
