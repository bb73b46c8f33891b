#include "obsfm/image/image_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <exiv2/exiv2.hpp>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"

namespace obsfm {
namespace {

using Bytes = std::string_view;

uint8_t At(Bytes b, size_t i) { return static_cast<uint8_t>(b[i]); }

bool IsJpeg(Bytes b) {
  return b.size() >= 3 && At(b, 0) == 0xFF && At(b, 1) == 0xD8 &&
         At(b, 2) == 0xFF;
}

bool IsPng(Bytes b) { return b.rfind("\x89PNG\r\n\x1a\n", 0) == 0; }

// Offset just past the entropy-coded data that starts at `pos`: at the next
// marker (0xFF not followed by a stuffed 0x00 or a restart marker), or the
// end of the file.
size_t SkipEntropyData(Bytes b, size_t pos) {
  while (pos + 1 < b.size()) {
    // memchr: the entropy-coded data are most of a large image.
    const void* ff = std::memchr(b.data() + pos, 0xFF, b.size() - pos - 1);
    if (!ff) return b.size();
    pos = static_cast<size_t>(static_cast<const char*>(ff) - b.data());
    const uint8_t next = At(b, pos + 1);
    if (next == 0x00 || (next >= 0xD0 && next <= 0xD7)) {
      pos += 2;
      continue;
    }
    return pos;
  }
  return b.size();
}

// Walks the JPEG's segments and scans to its end-of-image marker; an empty
// string when complete, else what is wrong.
std::string JpegStructureProblem(Bytes b) {
  const auto cut_short = [&]() {
    return fmt::format(
        "truncated: the file ends ({} bytes) before the JPEG's end-of-image "
        "marker (a partial copy?)",
        b.size());
  };
  size_t pos = 2;
  while (pos < b.size()) {
    if (At(b, pos) != 0xFF) {
      return fmt::format("corrupt JPEG: no segment marker at byte {}", pos);
    }
    while (pos < b.size() && At(b, pos) == 0xFF) ++pos;  // fill bytes
    if (pos >= b.size()) return cut_short();
    const uint8_t marker = At(b, pos++);
    if (marker == 0xD9) return "";  // end of image
    if ((marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) continue;
    if (pos + 2 > b.size()) return cut_short();
    const size_t length = (size_t{At(b, pos)} << 8) | At(b, pos + 1);
    if (length < 2) {
      return fmt::format("corrupt JPEG: segment length {} at byte {}", length,
                         pos);
    }
    pos += length;
    if (pos > b.size()) return cut_short();
    if (marker == 0xDA) {  // start of scan: entropy-coded data follow
      pos = SkipEntropyData(b, pos);
      if (pos >= b.size()) return cut_short();
    }
  }
  return cut_short();
}

// A PNG ends with its IEND chunk (length 0, type, CRC).
std::string PngStructureProblem(Bytes b) {
  static const Bytes kIend("\0\0\0\0IEND\xAE\x42\x60\x82", 12);
  if (b.size() < 8 + 25 + 12 ||
      b.compare(b.size() - kIend.size(), kIend.size(), kIend) != 0) {
    return fmt::format(
        "truncated: the file ends ({} bytes) without the PNG's IEND chunk (a "
        "partial copy?)",
        b.size());
  }
  return "";
}

ImageFileInfo HeaderSize(const std::string& path, Bytes bytes) {
  InitExiv2Once();
  ImageFileInfo info;
  try {
    auto image = Exiv2::ImageFactory::open(
        reinterpret_cast<const Exiv2::byte*>(bytes.data()),
        static_cast<long>(bytes.size()));
    image->readMetadata();
    info.width = image->pixelWidth();
    info.height = image->pixelHeight();
  } catch (const Exiv2::AnyError& e) {
    throw InputError(path, 0, std::string("not a readable image: ") + e.what());
  }
  if (info.width <= 0 || info.height <= 0) {
    throw InputError(path, 0,
                     "not a readable image: no image size in its header");
  }
  return info;
}

ImageFileInfo Inspect(const std::string& path, Bytes bytes,
                      const ImageReadOptions& options) {
  options.Check();
  if (bytes.empty()) throw InputError(path, 0, "is empty, not an image");
  // The structure first: a header parser's complaint about a file cut
  // short ("failed to read image data") does not say that it was.
  const std::string problem = IsJpeg(bytes)  ? JpegStructureProblem(bytes)
                              : IsPng(bytes) ? PngStructureProblem(bytes)
                                             : "";
  if (!problem.empty()) throw InputError(path, 0, problem);
  const ImageFileInfo info = HeaderSize(path, bytes);
  const int64_t pixels = int64_t{info.width} * info.height;
  if (pixels > options.max_pixels) {
    throw InputError(
        path, 0,
        fmt::format("declares {} x {} pixels ({:.0f} MP), more than the "
                    "limit of {:.0f} MP (--max-image-megapixels); not decoded",
                    info.width, info.height, pixels / 1e6,
                    options.max_pixels / 1e6));
  }
  return info;
}

// A file's bytes mapped read-only: a header check of a 400 MB image reads
// what it needs, and copies nothing.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path) {
    const int fd = OpenInputFile(path);
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      // Not a regular file (a pipe): read as a stream.
      ::close(fd);
      copy_ = ReadFileBytes(path);
      view_ = copy_;
      return;
    }
    size_ = static_cast<size_t>(st.st_size);
    if (size_ > 0) {
      data_ = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    }
    const int error = errno;
    ::close(fd);
    if (data_ == MAP_FAILED) {
      data_ = nullptr;
      throw InputError(path, 0,
                       std::string("cannot read: ") + std::strerror(error));
    }
    view_ = Bytes(static_cast<const char*>(data_), data_ ? size_ : 0);
  }
  ~MappedFile() {
    if (data_) ::munmap(data_, size_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  Bytes bytes() const { return view_; }

 private:
  void* data_ = nullptr;
  size_t size_ = 0;
  std::string copy_;
  Bytes view_;
};

}  // namespace

void ImageReadOptions::Check() const {
  if (max_pixels < 1) throw std::invalid_argument("max_pixels must be >= 1");
}

void InitExiv2Once() {
  static std::once_flag once;
  std::call_once(once, [] {
    Exiv2::XmpParser::initialize();
    Exiv2::LogMsg::setLevel(Exiv2::LogMsg::mute);
    try {
      Exiv2::XmpProperties::registerNs("http://www.dji.com/drone-dji/1.0/",
                                       "drone-dji");
    } catch (const Exiv2::AnyError&) {
      // Already registered.
    }
  });
}

std::string ImageFileFingerprint(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw InputError(path, 0, "cannot open it");
  const std::streamoff size = in.tellg();
  constexpr std::streamoff kHead = 256 << 10, kTail = 64 << 10;
  std::string head(static_cast<size_t>(std::min(size, kHead)), '\0');
  in.seekg(0);
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  std::string tail(static_cast<size_t>(std::min(size, kTail)), '\0');
  in.seekg(size - static_cast<std::streamoff>(tail.size()));
  in.read(tail.data(), static_cast<std::streamsize>(tail.size()));
  if (!in) throw InputError(path, 0, "cannot read it");
  return fmt::format("{}:{:016x}", size, Fnv1a64(tail, Fnv1a64(head)));
}

ImageFileInfo InspectImageFile(const std::string& path,
                               const ImageReadOptions& options) {
  const MappedFile file(path);
  return Inspect(path, file.bytes(), options);
}

namespace {

// OpenCV's flag that has its JPEG decoder scale by 1 / reduction.
int ReducedDecodeFlag(int reduction) {
  switch (reduction) {
    case 1:
      return 0;
    case 2:
      return cv::IMREAD_REDUCED_GRAYSCALE_2;
    case 4:
      return cv::IMREAD_REDUCED_GRAYSCALE_4;
    case 8:
      return cv::IMREAD_REDUCED_GRAYSCALE_8;
  }
  throw std::invalid_argument("reduction must be 1, 2, 4 or 8");
}

}  // namespace

cv::Mat ReadImageFileReduced(const std::string& path, int imread_flags,
                             int reduction, const ImageReadOptions& options,
                             ImageFileInfo* stored) {
  const int reduced_flag = ReducedDecodeFlag(reduction);
  const std::string bytes = ReadFileBytes(path);
  const ImageFileInfo info = Inspect(path, bytes, options);
  if (stored) *stored = info;
  // Only the JPEG decoder scales itself; OpenCV would decimate the others.
  if (!IsJpeg(bytes)) reduction = 1;
  const int flags = imread_flags | cv::IMREAD_IGNORE_ORIENTATION |
                    (reduction > 1 ? reduced_flag : 0);
  cv::Mat pixels;
  try {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                         const_cast<char*>(bytes.data()));
    pixels = cv::imdecode(buffer, flags);
  } catch (const cv::Exception& e) {
    throw InputError(path, 0, "cannot decode it: " + e.msg);
  }
  if (pixels.empty()) throw InputError(path, 0, "cannot decode it");
  const int width = (info.width + reduction - 1) / reduction;
  const int height = (info.height + reduction - 1) / reduction;
  if (pixels.cols != width || pixels.rows != height) {
    throw InputError(
        path, 0,
        fmt::format("decodes to {} x {} pixels, its header says "
                    "{} x {}{}",
                    pixels.cols, pixels.rows, info.width, info.height,
                    reduction > 1 ? fmt::format(" (1 / {}: {} x {})", reduction,
                                                width, height)
                                  : ""));
  }
  return pixels;
}

int LargestDecodeReduction(int side, int at_least) {
  // A side decoded at 1 / r is ceil(side / r) >= side / r.
  int reduction = 1;
  while (reduction < 8 && int64_t{2} * reduction * at_least <= side) {
    reduction *= 2;
  }
  return reduction;
}

cv::Mat ReadImageFile(const std::string& path, int imread_flags,
                      const ImageReadOptions& options) {
  return ReadImageFileReduced(path, imread_flags, 1, options, nullptr);
}

}  // namespace obsfm
