#include "obsfm/image/image_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "obsfm/testing/test_dir.h"
#include "obsfm/util/error.h"

namespace obsfm {
namespace {

cv::Mat Pattern(int width, int height) {
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.at<cv::Vec3b>(y, x) =
          cv::Vec3b(x * 7 % 256, y * 5 % 256, (x * y) % 256);
    }
  }
  return image;
}

std::string Encoded(const cv::Mat& image, const std::string& ext) {
  std::vector<uchar> buffer;
  cv::imencode(ext, image, buffer);
  return std::string(buffer.begin(), buffer.end());
}

std::string Write(const std::filesystem::path& path, const std::string& data) {
  std::ofstream(path, std::ios::binary) << data;
  return path.string();
}

// The message of the InputError `f` throws, which must name `path`.
template <typename F>
std::string ErrorOf(F f, const std::string& path) {
  try {
    f();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    return e.message();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

TEST(ImageFile, SizeFromTheHeaderAndPixelsOfWholeFiles) {
  ScopedTestDir dir;
  const cv::Mat image = Pattern(96, 64);
  for (const std::string ext : {".jpg", ".png", ".tif"}) {
    const std::string path =
        Write(dir.path() / ("a" + ext), Encoded(image, ext));
    const ImageFileInfo info = InspectImageFile(path);
    EXPECT_EQ(info.width, 96) << ext;
    EXPECT_EQ(info.height, 64) << ext;
    const cv::Mat read = ReadImageFile(path, cv::IMREAD_COLOR);
    ASSERT_EQ(read.cols, 96);
    ASSERT_EQ(read.rows, 64);
    if (ext != ".jpg") {
      EXPECT_EQ(cv::norm(read, image, cv::NORM_INF), 0) << ext;
    }
  }
}

// A JPEG is decoded at 1 / 2, 1 / 4 and 1 / 8 of its size (each side rounded
// up), a low-passed copy of the whole decode; other formats whole.
TEST(ImageFile, JpegsAreDecodedReducedAndOtherFormatsWhole) {
  ScopedTestDir dir;
  cv::Mat smooth(357, 637, CV_8UC3);
  for (int y = 0; y < smooth.rows; ++y) {
    for (int x = 0; x < smooth.cols; ++x) {
      smooth.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uchar>(128 + 100 * std::sin(x / 40.0)),
                    static_cast<uchar>(128 + 100 * std::cos(y / 30.0)),
                    static_cast<uchar>((x + y) / 4));
    }
  }
  const std::string jpeg = Write(dir.path() / "a.jpg", Encoded(smooth, ".jpg"));
  const cv::Mat whole = ReadImageFile(jpeg, cv::IMREAD_COLOR);
  for (const int reduction : {1, 2, 4, 8}) {
    ImageFileInfo stored;
    const cv::Mat reduced =
        ReadImageFileReduced(jpeg, cv::IMREAD_COLOR, reduction, {}, &stored);
    EXPECT_EQ(stored.width, 637);
    EXPECT_EQ(stored.height, 357);
    ASSERT_EQ(reduced.cols, (637 + reduction - 1) / reduction) << reduction;
    ASSERT_EQ(reduced.rows, (357 + reduction - 1) / reduction) << reduction;
    // Against the whole decode resized by area, away from the edge blocks.
    cv::Mat area;
    cv::resize(whole, area, reduced.size(), 0, 0, cv::INTER_AREA);
    const cv::Rect inner(2, 2, reduced.cols - 4, reduced.rows - 4);
    EXPECT_LT(cv::norm(reduced(inner), area(inner), cv::NORM_L1) /
                  (inner.area() * 3.0),
              3.0)
        << reduction;
  }
  const std::string png = Write(dir.path() / "a.png", Encoded(smooth, ".png"));
  ImageFileInfo stored;
  const cv::Mat read =
      ReadImageFileReduced(png, cv::IMREAD_COLOR, 4, {}, &stored);
  EXPECT_EQ(read.cols, 637);
  EXPECT_EQ(cv::norm(read, smooth, cv::NORM_INF), 0);
  EXPECT_THROW(ReadImageFileReduced(jpeg, cv::IMREAD_COLOR, 3, {}, &stored),
               std::invalid_argument);
}

TEST(ImageFile, LargestDecodeReductionKeepsTheSideWanted) {
  EXPECT_EQ(LargestDecodeReduction(4000, 1200), 2);  // 2000, not 1000
  EXPECT_EQ(LargestDecodeReduction(4000, 1000), 4);  // exactly 1000
  EXPECT_EQ(LargestDecodeReduction(3999, 1000), 2);
  EXPECT_EQ(LargestDecodeReduction(4000, 3200), 1);
  EXPECT_EQ(LargestDecodeReduction(100000, 300), 8);  // at most 8
  EXPECT_EQ(LargestDecodeReduction(500, 1000), 1);
}

// A JPEG that declares 30000 x 30000 pixels (3.6 GB decoded) is refused
// from its header, at once.
TEST(ImageFile, ADecompressionBombIsRefusedBeforeDecoding) {
  ScopedTestDir dir;
  std::string jpeg = Encoded(Pattern(32, 32), ".jpg");
  const size_t sof = jpeg.find("\xFF\xC0");
  ASSERT_NE(sof, std::string::npos);
  for (size_t k : {sof + 5, sof + 7}) {  // height, width: 30000 = 0x7530
    jpeg[k] = '\x75';
    jpeg[k + 1] = '\x30';
  }
  const std::string path = Write(dir.path() / "bomb.jpg", jpeg);
  // Refused by the header's size, before any decoding.
  const std::string message =
      ErrorOf([&] { ReadImageFile(path, cv::IMREAD_COLOR); }, path);
  EXPECT_NE(message.find("declares 30000 x 30000 pixels (900 MP), more than "
                         "the limit of 250 MP (--max-image-megapixels); not "
                         "decoded"),
            std::string::npos)
      << message;
  ImageReadOptions small;
  small.max_pixels = 1000;
  const std::string normal =
      Write(dir.path() / "normal.png", Encoded(Pattern(40, 30), ".png"));
  EXPECT_NE(ErrorOf([&] { InspectImageFile(normal, small); }, normal)
                .find("declares 40 x 30 pixels"),
            std::string::npos);
}

TEST(ImageFile, TruncatedFilesAreRefused) {
  ScopedTestDir dir;
  const cv::Mat image = Pattern(200, 150);
  for (const std::string ext : {".jpg", ".png"}) {
    const std::string whole = Encoded(image, ext);
    for (const double kept : {0.5, 0.9}) {
      const std::string path =
          Write(dir.path() / ("cut" + ext),
                whole.substr(0, static_cast<size_t>(kept * whole.size())));
      const std::string message =
          ErrorOf([&] { ReadImageFile(path, cv::IMREAD_COLOR); }, path);
      EXPECT_NE(message.find("truncated"), std::string::npos)
          << ext << " " << kept << ": " << message;
    }
    // Two bytes short of whole: a JPEG without its end-of-image marker.
    const std::string path =
        Write(dir.path() / ("short" + ext), whole.substr(0, whole.size() - 2));
    EXPECT_NE(ErrorOf([&] { InspectImageFile(path); }, path).find("truncated"),
              std::string::npos);
  }
}

TEST(ImageFile, NonImagesAreInputErrorsNamingTheFile) {
  ScopedTestDir dir;
  const std::string empty = Write(dir.path() / "empty.jpg", "");
  EXPECT_NE(ErrorOf([&] { InspectImageFile(empty); }, empty).find("empty"),
            std::string::npos);
  const std::string text = Write(dir.path() / "text.jpg", "not an image\n");
  EXPECT_NE(ErrorOf([&] { ReadImageFile(text, cv::IMREAD_COLOR); }, text)
                .find("not a readable image"),
            std::string::npos);
  const std::string missing = (dir.path() / "missing.jpg").string();
  ErrorOf([&] { InspectImageFile(missing); }, missing);
  // The JPEG markers are right but the entropy data are garbage.
  std::string jpeg = Encoded(Pattern(64, 64), ".jpg");
  const size_t sos = jpeg.find("\xFF\xDA");
  ASSERT_NE(sos, std::string::npos);
  ErrorOf(
      [&] {
        const std::string path =
            Write(dir.path() / "markers_only.jpg", jpeg.substr(0, sos));
        ReadImageFile(path, cv::IMREAD_COLOR);
      },
      (dir.path() / "markers_only.jpg").string());
}

}  // namespace
}  // namespace obsfm
