// SIFT extraction per image on every backend of this machine, in one run:
//   obsfm_bench_sift IMAGE [--sizes 1000x750,2000x1500,3200x2400]
// e.g. IMAGE = ../shared/data/brighton_beach/images/DJI_0018.JPG, resized
// to each size. Rows: the CPU path on 1 thread, on all threads (3 images a
// thread, seconds an image = wall / images, each after a warm-up image), the
// same with VLFeat's own loops (and how many features are identical), OpenCV's
// SIFT (its own threads), then each Vulkan and OpenCL device (lavapipe and PoCL
// on a CPU-only machine) with its kernel profile, device bytes, and agreement
// with the CPU path (features within 0.01 px); then the rates of the
// kernels whose work is counted (blur GFLOP/s, bytes of the plane-wise
// kernels) as shares of the device's fp32 peak and copy bandwidth
// (MeasurePeaks says how each is found). Peak host RSS at the end.
#include <fmt/format.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstring>
#include <latch>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>
#include <vector>

#include "host/gpu_sift/gpu_sift_extractor.h"
#include "host/register_backends.h"
#include "obsfm/feature/sift.h"
#include "obsfm/util/error.h"
#include "obsfm/util/timer.h"
#include "sift_params.h"  // shaders/include: the kernels' parameters
#include "tools/bench/cpu_peak.h"

namespace obsfm {
namespace {

struct Features {
  FeatureKeypoints keypoints;
  FeatureDescriptors descriptors;
};

Features Run(const FeatureExtractor& e, const cv::Mat& image, double* s) {
  Features f;
  Timer timer;
  e.Extract(image, &f.keypoints, &f.descriptors);
  *s = timer.ElapsedSeconds();
  return f;
}

// Fraction of the reference's features the other list has at the same
// index within 0.01 px.
double Agreement(const Features& reference, const Features& other) {
  size_t same = 0;
  for (size_t i = 0;
       i < std::min(reference.keypoints.size(), other.keypoints.size()); ++i) {
    const auto& a = reference.keypoints[i];
    const auto& b = other.keypoints[i];
    same += std::hypot(a.x - b.x, a.y - b.y) < 0.01;
  }
  return reference.keypoints.empty()
             ? 1.0
             : static_cast<double>(same) / reference.keypoints.size();
}

// A device's yardsticks: its fp32 rate (flops a second, a multiply-add
// two) and its copy bandwidth (bytes read and written a second).
struct DevicePeaks {
  double flops = 0, bytes = 0;
  std::string flops_from, bytes_from;
};

struct ProbeParams {
  sift_probe_PARAMS
};

// Seconds of one sift_probe dispatch of `function` over `items` (in, out,
// and in again as its table), run twice: the first warms up.
double TimeProbe(gpu::KernelDevice& device, int function, int items,
                 gpu::KernelDevice::BufferId in,
                 gpu::KernelDevice::BufferId out) {
  const ProbeParams params{items, function};
  float sink = 0;
  for (int run = 0; run < 2; ++run) {
    device.ResetProfile();
    device.Run(gpu::Kernel::kSiftProbe, {in, out, in}, &params, sizeof(params),
               items);
    device.Read(out, &sink, sizeof(sink));
  }
  return device.kernel_seconds()[static_cast<int>(gpu::Kernel::kSiftProbe)];
}

// Bytes read and written a second by memcpy of 256 MiB, the best of three.
double MemcpyBandwidth() {
  constexpr size_t kBytes = size_t{256} << 20;
  std::vector<char> a(kBytes, 1), b(kBytes, 2);
  double best = 0;
  for (int run = 0; run < 3; ++run) {
    Timer timer;
    std::memcpy(b.data(), a.data(), kBytes);
    best = std::max(best, 2.0 * kBytes / timer.ElapsedSeconds());
    std::swap(a, b);
  }
  return best;
}

// On a CPU device (lavapipe, PoCL) the peaks are this machine's: the
// register loop's fma rate of one core times the hardware threads, which
// the drivers spread their work over, and memcpy's bandwidth. On a GPU,
// sift_probe on the device: chains of fma, and a copy of 128 MiB.
DevicePeaks MeasurePeaks(gpu::KernelDevice& device, double cpu_flops) {
  DevicePeaks peaks;
  if (device.is_cpu()) {
    peaks.flops = cpu_flops;
    peaks.flops_from = "this CPU's fma loop, all threads";
    peaks.bytes = MemcpyBandwidth();
    peaks.bytes_from = "memcpy";
  } else {
    constexpr int kItems = 1 << 20, kSteps = 2048;
    const float in[4] = {kSteps, 0.999f, 0, 0};
    const auto values = device.Create(sizeof(in));
    device.Write(values, in, sizeof(in));
    const auto out = device.Create(kItems * sizeof(float));
    const double s = TimeProbe(device, 8, kItems, values, out);
    if (s > 0) peaks.flops = 64.0 * kSteps * kItems / s;
    peaks.flops_from = "the device's fma loop";
    device.Release(values);
    device.Release(out);
    constexpr int kVectors = 1 << 23;  // 128 MiB: what every device binds
    const size_t bytes = 16 * static_cast<size_t>(kVectors);
    const auto src = device.Create(bytes), dst = device.Create(bytes);
    const double copy = TimeProbe(device, 9, kVectors, src, dst);
    if (copy > 0) peaks.bytes = 2.0 * bytes / copy;
    peaks.bytes_from = "the device's copy kernel";
    device.Release(src);
    device.Release(dst);
  }
  return peaks;
}

// Each kernel's share of the time, then the rates of those whose work the
// extractor counts, against the device's peaks.
void PrintProfile(const gpu::KernelDevice& device, const DevicePeaks& peaks) {
  double total = 0;
  for (double s : device.kernel_seconds()) total += s;
  std::string line;
  for (int k = 0; k < gpu::kNumKernels; ++k) {
    const double s = device.kernel_seconds()[k];
    if (s <= 0) continue;
    line +=
        fmt::format(" {} {:.0f}%", gpu::KernelName(static_cast<gpu::Kernel>(k)),
                    100 * s / total);
  }
  fmt::print("    kernels {:.3f} s:{}\n", total, line);
  fmt::print("    peaks: fp32 {:.1f} GFLOP/s ({}), copy {:.1f} GB/s ({})\n",
             peaks.flops / 1e9, peaks.flops_from, peaks.bytes / 1e9,
             peaks.bytes_from);
  for (int k = 0; k < gpu::kNumKernels; ++k) {
    const double s = device.kernel_seconds()[k];
    const double flops = device.kernel_flops()[k];
    const double bytes = device.kernel_bytes()[k];
    if (s <= 0 || (flops <= 0 && bytes <= 0)) continue;
    std::string rates;
    if (flops > 0 && peaks.flops > 0) {
      rates += fmt::format(" {:.1f} GFLOP/s ({:.1f} % of fp32 peak)",
                           flops / s / 1e9, 100 * flops / s / peaks.flops);
    }
    if (bytes > 0 && peaks.bytes > 0) {
      rates += fmt::format(" {:.1f} GB/s ({:.1f} % of copy)", bytes / s / 1e9,
                           100 * bytes / s / peaks.bytes);
    }
    fmt::print("    {} {:.3f} s:{}\n",
               gpu::KernelName(static_cast<gpu::Kernel>(k)), s, rates);
  }
}

// Seconds an image of throughput, each thread extracting kImagesAThread
// images in turn after one that is not timed: the extract stage's workers
// keep their scale-space buffers from one image to the next, so only a
// worker's first image pays for allocating them.
constexpr int kImagesAThread = 3;
double SecondsAnImage(const FeatureExtractor& extractor, const cv::Mat& image,
                      int threads) {
  std::latch warm(threads), start(1);
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      double unused;
      Run(extractor, image, &unused);
      warm.count_down();
      start.wait();
      for (int i = 0; i < kImagesAThread; ++i) Run(extractor, image, &unused);
    });
  }
  warm.wait();
  Timer timer;
  start.count_down();
  for (auto& t : pool) t.join();
  return timer.ElapsedSeconds() / (threads * kImagesAThread);
}

// Features equal in position, shape and every descriptor byte.
size_t Identical(const Features& a, const Features& b) {
  size_t same = 0;
  for (size_t i = 0; i < std::min(a.keypoints.size(), b.keypoints.size());
       ++i) {
    const FeatureKeypoint &p = a.keypoints[i], &q = b.keypoints[i];
    same += p.x == q.x && p.y == q.y && p.a11 == q.a11 && p.a12 == q.a12 &&
            p.a21 == q.a21 && p.a22 == q.a22 &&
            a.descriptors.row(i) == b.descriptors.row(i);
  }
  return same;
}

int Main(int argc, char** argv) {
  CLI::App app("SIFT extraction time per image on every backend");
  std::string path, sizes_flag = "1000x750,2000x1500,3200x2400";
  app.add_option("image", path, "an image, resized to each size")->required();
  app.add_option("--sizes", sizes_flag, "WxH list");
  bool vlfeat_rows = true;
  app.add_flag("!--no-vlfeat-loops", vlfeat_rows,
               "leave out the rows of VLFeat's own loops");
  bool cpu_only = false;
  app.add_flag("--cpu-only", cpu_only,
               "only the CPU path's rows (for a profiler)");
  CLI11_PARSE(app, argc, argv);
  cv::Mat grey;
  try {
    grey = ReadGreyImage(path);
  } catch (const obsfm::InputError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  std::vector<cv::Size> sizes;
  for (size_t at = 0; at < sizes_flag.size();) {
    const size_t comma = std::min(sizes_flag.find(',', at), sizes_flag.size());
    int w = 0, h = 0;
    if (std::sscanf(sizes_flag.substr(at, comma - at).c_str(), "%dx%d", &w,
                    &h) != 2) {
      fmt::print(stderr, "error: --sizes: {} is not WxH\n", sizes_flag);
      return 2;
    }
    sizes.emplace_back(w, h);
    at = comma + 1;
  }
  const ComputeRegistry& registry = host::BuiltRegistry();
  const int threads =
      std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const double cpu_flops =
      __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")
          ? 2 * FmaPeak() * threads
          : 0;
  SiftExtractionOptions options;
  SiftExtractionOptions vlfeat_loops = options;
  vlfeat_loops.vectorized = false;
  const auto cpu = CreateVlfeatSiftExtractor(options);
  const auto cpu_vlfeat = CreateVlfeatSiftExtractor(vlfeat_loops);
  for (const cv::Size size : sizes) {
    cv::Mat image;
    cv::resize(grey, image, size, 0, 0, cv::INTER_AREA);
    fmt::print("{}x{}:\n", size.width, size.height);
    double s = 0;
    Run(*cpu, image, &s);  // warm-up: this thread's buffers
    const Features reference = Run(*cpu, image, &s);
    fmt::print("  cpu 1 thread         {:7.3f} s  {} features\n", s,
               reference.keypoints.size());
    fmt::print("  cpu {} threads        {:7.3f} s an image\n", threads,
               SecondsAnImage(*cpu, image, threads));
    if (vlfeat_rows) {
      Run(*cpu_vlfeat, image, &s);  // warm-up
      const Features loops = Run(*cpu_vlfeat, image, &s);
      fmt::print(
          "  vlfeat loops 1 thread{:7.3f} s  {} features, {} identical "
          "(keypoint and descriptor bytes)\n",
          s, loops.keypoints.size(), Identical(reference, loops));
      fmt::print("  vlfeat loops {} threads{:6.3f} s an image\n", threads,
                 SecondsAnImage(*cpu_vlfeat, image, threads));
    }
    if (cpu_only) continue;
    {
      const auto sift = cv::SIFT::create();
      std::vector<cv::KeyPoint> keypoints;
      cv::Mat descriptors;
      Timer timer;
      sift->detectAndCompute(image, cv::noArray(), keypoints, descriptors);
      fmt::print("  opencv sift          {:7.3f} s  {} features\n",
                 timer.ElapsedSeconds(), keypoints.size());
    }
    for (const ComputeDevice& d : registry.Inventory().devices) {
      if (d.backend == ComputeBackend::kCpu) continue;
      SiftExtractionOptions o = options;
      o.compute = {d.backend, std::to_string(d.index)};
      std::unique_ptr<FeatureExtractor> gpu;
      try {
        gpu = FeatureExtractor::Create(o, registry);
      } catch (const std::exception& e) {
        fmt::print("  {} {}: {}\n", BackendName(d.backend), d.name, e.what());
        continue;
      }
      gpu::KernelDevice* device = gpu::GpuSiftDevice(*gpu);
      const DevicePeaks peaks = MeasurePeaks(*device, cpu_flops);
      Run(*gpu, image, &s);  // warm-up: pipelines, buffers
      device->ResetProfile();
      const Features f = Run(*gpu, image, &s);
      fmt::print(
          "  {:6} {:30.30} {:7.3f} s  {} features, {:.4f} as the CPU "
          "path's, {} MB device buffers\n",
          BackendName(d.backend), d.name, s, f.keypoints.size(),
          Agreement(reference, f), device->peak_bytes() >> 20);
      PrintProfile(*device, peaks);
    }
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  fmt::print("peak RSS {} MB\n", usage.ru_maxrss >> 10);
  return 0;
}

}  // namespace
}  // namespace obsfm

int main(int argc, char** argv) { return obsfm::Main(argc, argv); }
