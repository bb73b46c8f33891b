// Gaussian blur throughput of each compute backend (CPU reference, Vulkan,
// OpenCL) at SIFT's sigma 1.6: wall time per blur including transfers, and
// the device's own kernel time. ImageOps come through the compute registry,
// as in the obsfm program.
//   obsfm_bench_blur [--sizes 1000x750 4000x3000] [--sigma 1.6] [--repeat 3]
//                    [--device N|NAME]
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <random>

#include "host/register_backends.h"
#include "obsfm/compute/image_ops.h"
#include "obsfm/util/timer.h"

int main(int argc, char** argv) {
  using namespace obsfm;
  CLI::App app{"Blur throughput per compute backend"};
  std::vector<std::string> sizes = {"1000x750", "4000x3000"};
  double sigma = 1.6;
  int repeat = 3;
  app.add_option("--sizes", sizes, "WIDTHxHEIGHT")->capture_default_str();
  app.add_option("--sigma", sigma)->capture_default_str();
  app.add_option("--repeat", repeat)->capture_default_str();
  std::string device;
  app.add_option("--device", device,
                 "device index or name for the Vulkan and OpenCL backends");
  CLI11_PARSE(app, argc, argv);
  host::RegisterComputeBackends(ComputeRegistry::Default());
  fmt::print("{:<44} {:>10} {:>10} {:>11} {:>12}\n", "backend / device", "size",
             "wall ms", "kernel ms", "MPixel/s");
  for (const ComputeBackend b : {ComputeBackend::kCpu, ComputeBackend::kVulkan,
                                 ComputeBackend::kOpenCl}) {
    std::unique_ptr<ImageOps> ops;
    try {
      ops = CreateImageOps({b, b == ComputeBackend::kCpu ? "" : device});
    } catch (const std::exception& e) {
      fmt::print("{:<44} unavailable: {}\n", BackendName(b), e.what());
      continue;
    }
    for (const std::string& size : sizes) {
      int w = 0, h = 0;
      if (std::sscanf(size.c_str(), "%dx%d", &w, &h) != 2) return 2;
      cv::Mat image(h, w, CV_32F);
      std::mt19937 rng(1);
      std::uniform_real_distribution<float> u(0, 1);
      for (int i = 0; i < w * h; ++i) image.ptr<float>()[i] = u(rng);
      ops->GaussianBlur(image, sigma);  // warm-up (program builds, caches)
      double wall = 0, kernel = 0;
      for (int r = 0; r < repeat; ++r) {
        Timer t;
        ops->GaussianBlur(image, sigma);
        wall += t.ElapsedSeconds();
        kernel += ops->last_kernel_seconds();
      }
      wall /= repeat;
      kernel /= repeat;
      fmt::print("{:<44} {:>10} {:>10.1f} {:>11.1f} {:>12.1f}\n",
                 ops->device_name().substr(0, 44), size, 1e3 * wall,
                 1e3 * kernel, w * h / wall / 1e6);
    }
  }
  return 0;
}
