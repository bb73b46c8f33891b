// COLMAP pair lists (pipeline/match_stage.h) against a database of four
// images, names with a space and non-ASCII bytes among them.
#include "fuzz/fuzz_database.h"
#include "fuzz/fuzz_input.h"
#include "obsfm/io/database.h"
#include "obsfm/pipeline/match_stage.h"

namespace {

obsfm::Database& FourImages() {
  static const std::string path = obsfm::fuzz::ScratchDatabasePath("pairs");
  static obsfm::Database database = obsfm::fuzz::MakeScratchDatabase(
      path, {"a.jpg", "b.jpg", "sub/c.JPG", "\xc3\xa9t\xc3\xa9.jpg"});
  return database;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  obsfm::fuzz::Quiet();
  FourImages();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return obsfm::fuzz::ParseAsFile(
      data, size, ".txt",
      [](const std::string& path) { obsfm::ReadPairList(path, FourImages()); });
}
