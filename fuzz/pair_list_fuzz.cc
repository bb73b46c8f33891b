// COLMAP pair lists (pipeline/match_stage.h) against a database of four
// images, names with a space and non-ASCII bytes among them.
#include <filesystem>

#include "fuzz/fuzz_input.h"
#include "obsfm/io/database.h"
#include "obsfm/pipeline/match_stage.h"

namespace {

obsfm::Database& FourImages() {
  static const std::string path = std::string(P_tmpdir) + "/obsfm_fuzz_pairs_" +
                                  std::to_string(getpid()) + ".db";
  static obsfm::Database database = [] {
    std::filesystem::remove(path);
    obsfm::Database db = obsfm::Database::Open(path);
    obsfm::DbCamera camera;
    camera.width = 100;
    camera.height = 80;
    camera.model = static_cast<int>(obsfm::CameraModelId::kSimpleRadial);
    camera.params = {90, 50, 40, 0};
    const int64_t camera_id = db.WriteCamera(camera);
    for (const char* name :
         {"a.jpg", "b.jpg", "sub/c.JPG", "\xc3\xa9t\xc3\xa9.jpg"}) {
      obsfm::DbImage image;
      image.name = name;
      image.camera_id = camera_id;
      db.WriteImage(image);
    }
    std::atexit([] { std::filesystem::remove(path); });
    return db;
  }();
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
