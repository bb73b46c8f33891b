#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

namespace obsfm {

// Reading image files safely: the size from the header before any pixel is
// decoded, a pixel limit, files cut short refused, every failure an
// InputError naming the file (never a library exception or a message on
// stderr that names nothing).
struct ImageReadOptions {
  // Images with more pixels are refused from their header: a 93 KB JPEG can
  // declare 30000 x 30000 pixels (3.6 GB decoded, a minute of CPU). The
  // default holds the largest aerial frames (150 MP medium format) with
  // room to spare.
  int64_t max_pixels = 250'000'000;

  void Check() const;  // throws std::invalid_argument
};

struct ImageFileInfo {
  int width = 0;  // as stored, before any EXIF orientation
  int height = 0;
};

// Width and height from the file's header (no pixel decoded), checked
// against the limit, and the file's structure: a JPEG must reach its
// end-of-image marker and a PNG its IEND chunk (a partial copy decodes
// without an error, the missing rows grey). Throws InputError naming the
// file.
ImageFileInfo InspectImageFile(const std::string& path,
                               const ImageReadOptions& options = {});

// InspectImageFile, then the pixels (cv::imread flags; the EXIF orientation
// is never applied), whose size must be the header's. Throws InputError
// naming the file.
cv::Mat ReadImageFile(const std::string& path, int imread_flags,
                      const ImageReadOptions& options = {});

// ReadImageFile of a JPEG at 1 / `reduction` of its stored size (1, 2, 4 or
// 8; each side rounded up), which the decoder does in its inverse DCT from
// the low frequencies alone, several times faster than decoding every pixel
// and then resizing. Other formats are decoded whole, as no decoder of
// theirs reduces without aliasing. `stored` gets the header's size.
cv::Mat ReadImageFileReduced(const std::string& path, int imread_flags,
                             int reduction, const ImageReadOptions& options,
                             ImageFileInfo* stored);

// The largest reduction for ReadImageFileReduced (1, 2, 4 or 8) at which a
// side of `side` pixels still decodes to `at_least` pixels or more.
int LargestDecodeReduction(int side, int at_least);

// What tells one image file from another under the same name, cheaply:
// its size and a hash of its first 256 KB (the EXIF with time and GPS) and
// last 64 KB. Throws InputError naming the file when it cannot be read.
std::string ImageFileFingerprint(const std::string& path);

// Exiv2's XMP parser set up once for threads, its log muted (warnings about
// makers' notes name no file), DJI's namespace registered.
void InitExiv2Once();

}  // namespace obsfm
