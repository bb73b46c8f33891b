#include "obsfm/image/image_file.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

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
