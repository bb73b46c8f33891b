#include "host/gpu_sift/kernel_image_ops.h"

#include "sift_params.h"  // shaders/include: the kernels' parameters

namespace obsfm::gpu {
namespace {

struct BlurParams {
  sift_blur_PARAMS
};
struct DownsampleParams {
  sift_downsample_PARAMS
};

class KernelImageOps : public ImageOps {
 public:
  explicit KernelImageOps(std::unique_ptr<KernelDevice> device)
      : device_(std::move(device)) {}

  ComputeBackend backend() const override { return device_->backend(); }
  std::string device_name() const override { return device_->name(); }

  cv::Mat GaussianBlur(const cv::Mat& image, double sigma) override {
    CheckFloatImage(image, "GaussianBlur");
    const std::vector<float> w = GaussianKernel(sigma);
    const size_t bytes = image.total() * sizeof(float);
    const auto src = Upload(image.ptr<float>(), bytes);
    const auto weights = Upload(w.data(), w.size() * sizeof(float));
    const auto tmp = device_->Create(bytes), dst = device_->Create(bytes);
    const int radius = static_cast<int>(w.size()) / 2;
    device_->ResetProfile();
    RunGaussianBlur(*device_, {src, tmp, dst, weights}, image.cols, image.rows,
                    radius);
    cv::Mat out(image.rows, image.cols, CV_32F);
    device_->Read(dst, out.ptr<float>(), bytes);
    last_kernel_seconds_ = KernelSeconds();
    for (const auto id : {src, weights, tmp, dst}) device_->Release(id);
    return out;
  }

  cv::Mat Downsample2x(const cv::Mat& image) override {
    CheckFloatImage(image, "Downsample2x");
    cv::Mat out((image.rows + 1) / 2, (image.cols + 1) / 2, CV_32F);
    const auto src = Upload(image.ptr<float>(), image.total() * sizeof(float));
    const auto dst = device_->Create(out.total() * sizeof(float));
    device_->ResetProfile();
    // The next octave's base kernel over the whole image as one tile.
    DownsampleParams p{};
    p.tile_width = image.cols;
    p.x_end = out.cols;
    p.y_end = out.rows;
    p.base_width = out.cols;
    device_->Run(Kernel::kSiftDownsample, {src, dst}, &p, sizeof(p),
                 out.total());
    device_->Read(dst, out.ptr<float>(), out.total() * sizeof(float));
    last_kernel_seconds_ = KernelSeconds();
    device_->Release(src);
    device_->Release(dst);
    return out;
  }

 private:
  KernelDevice::BufferId Upload(const void* data, size_t bytes) {
    const auto id = device_->Create(bytes);
    device_->Write(id, data, bytes);
    return id;
  }
  double KernelSeconds() const {
    double s = 0;
    for (double k : device_->kernel_seconds()) s += k;
    return s;
  }

  std::unique_ptr<KernelDevice> device_;
};

}  // namespace

void RunGaussianBlur(KernelDevice& device, const GaussianPass& pass, int width,
                     int height, int radius) {
  const auto items = [](int w, int h) {
    return static_cast<size_t>((w + 3) / 4) * ((h + 3) / 4);
  };
  // A pass: a multiply and an add a tap and output; the plane in and out.
  const double pixels = static_cast<double>(width) * height;
  device.CountWork(Kernel::kSiftBlur, 2 * 2.0 * (2 * radius + 1) * pixels,
                   2 * 8 * pixels);
  const BlurParams columns{width, height, radius, pass.src_offset, 0};
  device.Run(Kernel::kSiftBlur, {pass.src, pass.tmp, pass.weights}, &columns,
             sizeof(columns), items(width, height));
  const BlurParams rows{height, width, radius, 0, pass.dst_offset};
  device.Run(Kernel::kSiftBlur, {pass.tmp, pass.dst, pass.weights}, &rows,
             sizeof(rows), items(height, width));
}

std::unique_ptr<ImageOps> CreateKernelImageOps(
    std::unique_ptr<KernelDevice> device) {
  return std::make_unique<KernelImageOps>(std::move(device));
}

}  // namespace obsfm::gpu
