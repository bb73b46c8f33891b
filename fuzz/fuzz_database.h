#pragma once

// A scratch database for the targets that read one: a camera and images of
// the given names, in the system's temporary folder, removed at exit.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "obsfm/io/database.h"

namespace obsfm::fuzz {

// The path of this process's scratch database for `tag`.
inline std::string ScratchDatabasePath(const std::string& tag) {
  return std::string(P_tmpdir) + "/obsfm_fuzz_" + tag + "_" +
         std::to_string(getpid()) + ".db";
}

// Made once a process (`path` must live as long: a static).
inline Database MakeScratchDatabase(const std::string& path,
                                    const std::vector<const char*>& names) {
  std::filesystem::remove(path);
  Database db = Database::Open(path);
  DbCamera camera;
  camera.width = 100;
  camera.height = 80;
  camera.model = static_cast<int>(CameraModelId::kSimpleRadial);
  camera.params = {90, 50, 40, 0};
  const int64_t camera_id = db.WriteCamera(camera);
  for (const char* name : names) {
    DbImage image;
    image.name = name;
    image.camera_id = camera_id;
    db.WriteImage(image);
  }
  static const std::string* removed = &path;
  std::atexit([] { std::filesystem::remove(*removed); });
  return db;
}

}  // namespace obsfm::fuzz
