// Image metadata (priors/exif_reader.h): the file structure check, the
// header size, EXIF GPS and focal tags and DJI's XMP through exiv2.
#include "fuzz/fuzz_input.h"
#include "obsfm/image/image_file.h"
#include "obsfm/priors/exif_reader.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  obsfm::fuzz::Quiet();
  obsfm::InitExiv2Once();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return obsfm::fuzz::ParseAsFile(
      data, size, ".jpg", [](const std::string& path) {
        obsfm::FocalFromExif(obsfm::ReadImageMetadata(path, "fuzz.jpg"));
      });
}
