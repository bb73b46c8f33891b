// ODM gcp_list.txt files (priors/gcp_reader.h), CRS lines through PROJ, and
// the positions' checks on the Earth and against a GNSS frame
// (priors/gcp_positions.h).
#include "fuzz/fuzz_input.h"
#include "obsfm/priors/gcp_positions.h"
#include "obsfm/priors/gcp_reader.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  obsfm::fuzz::Quiet();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return obsfm::fuzz::ParseAsFile(
      data, size, ".txt", [](const std::string& path) {
        const obsfm::GcpFile file = obsfm::ReadGcpFile(path);
        Eigen::Vector2d origin;
        obsfm::GcpPositionsInFrame(file, std::nullopt, &origin);
        // A GNSS frame near the corpus's points (Zurich).
        obsfm::GcpPositionsInFrame(file, Eigen::Vector2d(47.371, 8.541),
                                   &origin);
      });
}
