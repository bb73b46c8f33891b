// POS CSV files (priors/pos_reader.h).
#include "fuzz/fuzz_input.h"
#include "obsfm/priors/pos_reader.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  obsfm::fuzz::Quiet();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return obsfm::fuzz::ParseAsFile(
      data, size, ".csv",
      [](const std::string& path) { obsfm::ReadPosFile(path); });
}
