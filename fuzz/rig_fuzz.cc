// Rig files (JSON, priors/rig.h).
#include "fuzz/fuzz_input.h"
#include "obsfm/priors/rig.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  obsfm::fuzz::Quiet();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return obsfm::fuzz::ParseAsFile(
      data, size, ".json",
      [](const std::string& path) { obsfm::ReadRigFile(path); });
}
