// ODM gcp_list.txt files (priors/gcp_reader.h), CRS lines through PROJ.
#include "fuzz/fuzz_input.h"
#include "obsfm/priors/gcp_reader.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  obsfm::fuzz::Quiet();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return obsfm::fuzz::ParseAsFile(
      data, size, ".txt",
      [](const std::string& path) { obsfm::ReadGcpFile(path); });
}
