// Parity of the image kernels: Vulkan (lavapipe on CPU-only machines),
// OpenCL (PoCL) and the CPU reference, on random and real images of odd
// sizes; the CPU reference against OpenCV's separable filter.
#include "obsfm/compute/image_ops.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "host/register_backends.h"

namespace obsfm {
namespace {

// The registry as the obsfm program fills it.
const ComputeRegistry& Registry() { return host::BuiltRegistry(); }

cv::Mat RandomImage(int width, int height, uint32_t seed) {
  cv::Mat m(height, width, CV_32F);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.05f, 1.0f);
  for (int i = 0; i < m.rows * m.cols; ++i) m.ptr<float>()[i] = u(rng);
  return m;
}

cv::Mat RealImage() {
  cv::Mat grey = cv::imread(
      std::string(OBSFM_TEST_DATA_DIR) + "/brighton_beach/images/DJI_0018.JPG",
      cv::IMREAD_GRAYSCALE);
  cv::Mat f;
  grey.convertTo(f, CV_32F, 1.0 / 255.0);
  // An odd crop.
  return f(cv::Rect(3, 5, 601, 347)).clone();
}

double MaxRelativeError(const cv::Mat& a, const cv::Mat& reference) {
  double worst = 0;
  for (int i = 0; i < reference.rows * reference.cols; ++i) {
    const double r = reference.ptr<float>()[i];
    const double d = std::abs(a.ptr<float>()[i] - r);
    worst = std::max(worst, d / std::max(std::abs(r), 1e-3));
  }
  return worst;
}

TEST(ImageOpsTest, ReferenceBlurMatchesOpenCv) {
  const cv::Mat image = RandomImage(131, 77, 1);
  for (const double sigma : {0.6, 1.6, 4.0}) {
    std::vector<float> weights = GaussianKernel(sigma);
    const cv::Mat kernel(static_cast<int>(weights.size()), 1, CV_32F,
                         weights.data());
    cv::Mat expected;
    cv::sepFilter2D(image, expected, CV_32F, kernel, kernel, cv::Point(-1, -1),
                    0, cv::BORDER_REPLICATE);
    EXPECT_LT(MaxRelativeError(ReferenceGaussianBlur(image, sigma), expected),
              1e-5)
        << sigma;
    EXPECT_LT(MaxRelativeError(CreateCpuImageOps()->GaussianBlur(image, sigma),
                               expected),
              1e-5);
  }
  double sum = 0;
  for (float w : GaussianKernel(2.0)) sum += w;
  EXPECT_NEAR(sum, 1.0, 1e-6);
  EXPECT_EQ(GaussianKernel(2.0).size(), 17u);  // radius ceil(4 sigma)
  EXPECT_EQ(GaussianKernel(0.1).size(), 3u);   // radius at least 1
  EXPECT_THROW(GaussianKernel(0), std::invalid_argument);
}

TEST(ImageOpsTest, CpuDownsampleTakesEveryOtherPixel) {
  const cv::Mat image = RandomImage(7, 5, 2);
  const cv::Mat half = ReferenceDownsample2x(image);
  ASSERT_EQ(half.cols, 4);
  ASSERT_EQ(half.rows, 3);
  EXPECT_EQ(half.at<float>(2, 3), image.at<float>(4, 6));
  EXPECT_EQ(half.at<float>(0, 0), image.at<float>(0, 0));
}

class GpuParityTest : public ::testing::TestWithParam<ComputeBackend> {};

TEST_P(GpuParityTest, MatchesTheCpuReference) {
  // A backend without a device here is a skip (a failure under
  // OBSFM_FAIL_ON_SKIP); one with a device must give its image operations.
  const ComputeInventory inventory = Registry().Inventory();
  for (const auto& [backend, why] : inventory.unavailable) {
    if (backend == GetParam()) GTEST_SKIP() << why;
  }
  // Named explicitly: auto never takes a software driver.
  const std::unique_ptr<ImageOps> ops =
      CreateImageOps({GetParam(), ""}, Registry());
  ASSERT_NE(ops, nullptr);
  std::vector<cv::Mat> images = {RandomImage(1, 1, 3), RandomImage(17, 13, 4),
                                 RandomImage(257, 129, 5),
                                 RandomImage(640, 361, 6), RealImage()};
  for (const cv::Mat& image : images) {
    for (const double sigma : {0.5, 1.6, 3.2, 12.0}) {
      const cv::Mat a = ops->GaussianBlur(image, sigma);
      const cv::Mat b = ReferenceGaussianBlur(image, sigma);
      ASSERT_EQ(a.size(), b.size());
      // The reference's loops and order: the same floats.
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0)
          << ops->device_name() << " " << image.cols << "x" << image.rows
          << " sigma " << sigma;
    }
    const cv::Mat a = ops->Downsample2x(image);
    const cv::Mat b = ReferenceDownsample2x(image);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << image.cols;
  }
  EXPECT_EQ(ops->backend(), GetParam());
}

INSTANTIATE_TEST_SUITE_P(Backends, GpuParityTest,
                         ::testing::Values(ComputeBackend::kVulkan,
                                           ComputeBackend::kOpenCl),
                         [](const auto& info) {
                           return BackendName(info.param);
                         });

TEST(ImageOpsTest, ExplicitBackendFailureSaysWhy) {
  // A device that does not exist: a clear error, never a silent fallback.
  for (const ComputeBackend b :
       {ComputeBackend::kVulkan, ComputeBackend::kOpenCl}) {
    // With a driver: the devices are listed; without: why there is none.
    try {
      CreateImageOps({b, "no such device 12345"}, Registry());
      FAIL() << "expected an error";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--device no such device 12345 "
                                           "matches no " +
                                           BackendName(b) + " device"),
                std::string::npos)
          << e.what();
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("backend " + BackendName(b)),
                std::string::npos)
          << e.what();
    }
  }
  // On a machine without a real GPU auto is the native CPU path.
  const auto ops = CreateImageOps({ComputeBackend::kAuto, ""}, Registry());
  ASSERT_NE(ops, nullptr);
  EXPECT_EQ(ops->backend(), Registry().Inventory().AutoDevice()
                                ? Registry().Inventory().AutoDevice()->backend
                                : ComputeBackend::kCpu);
}

}  // namespace
}  // namespace obsfm
