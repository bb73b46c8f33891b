// The database readers (io/database.h) against rows a damaged or crafted
// file can hold: a keypoints, descriptors, matches, two-view geometry or
// camera row with any row count, column count and blob. The input's first
// byte picks the table, the next 16 the rows and cols (int64), the rest is
// the blob.
#include <sqlite3.h>

#include <cstring>

#include "fuzz/fuzz_database.h"
#include "fuzz/fuzz_input.h"
#include "obsfm/io/database.h"

namespace {

const std::string& Path() {
  static const std::string path = obsfm::fuzz::ScratchDatabasePath("db");
  return path;
}

// One camera and two images, made once; each input replaces one row.
obsfm::Database& TwoImages() {
  static obsfm::Database database =
      obsfm::fuzz::MakeScratchDatabase(Path(), {"a.jpg", "b.jpg"});
  return database;
}

// The row, written through SQLite itself (the readers' own writers keep
// rows and blobs consistent).
void WriteRow(int table, int64_t rows, int64_t cols, const uint8_t* blob,
              size_t bytes) {
  static const char* kSql[] = {
      "INSERT OR REPLACE INTO keypoints VALUES (1, ?1, ?2, ?3)",
      "INSERT OR REPLACE INTO descriptors VALUES (1, ?1, ?2, ?3)",
      "INSERT OR REPLACE INTO matches VALUES (2147483649, ?1, ?2, ?3)",
      "INSERT OR REPLACE INTO two_view_geometries VALUES (2147483649, ?1, "
      "?2, ?3, 2, ?3, ?3, ?3, ?3, ?3)",
      "UPDATE cameras SET width = ?1, height = ?2, params = ?3"};
  sqlite3* db = nullptr;
  if (sqlite3_open(Path().c_str(), &db) != SQLITE_OK) std::abort();
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db, kSql[table], -1, &s, nullptr) != SQLITE_OK) {
    std::abort();
  }
  sqlite3_bind_int64(s, 1, rows);
  sqlite3_bind_int64(s, 2, cols);
  sqlite3_bind_blob(s, 3, bytes ? blob : nullptr, static_cast<int>(bytes),
                    SQLITE_TRANSIENT);
  if (sqlite3_step(s) != SQLITE_DONE) std::abort();
  sqlite3_finalize(s);
  sqlite3_close(db);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  obsfm::fuzz::Quiet();
  TwoImages();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 17 || size > (1 << 20)) return 0;
  const int table = data[0] % 5;
  int64_t rows = 0, cols = 0;
  std::memcpy(&rows, data + 1, 8);
  std::memcpy(&cols, data + 9, 8);
  WriteRow(table, rows, cols, data + 17, size - 17);
  obsfm::Database& db = TwoImages();
  obsfm::fuzz::ExpectOnlyInputErrors([&] {
    switch (table) {
      case 0:
        db.ReadKeypoints(1);
        break;
      case 1:
        db.ReadDescriptors(1);
        break;
      case 2:
        db.ReadMatches(1, 2);
        break;
      case 3:
        db.ReadTwoViewGeometry(2, 1);
        db.ReadVerifiedPairs();
        break;
      default:
        db.ReadCameras();
        break;
    }
  });
  // The next input starts from consistent rows.
  WriteRow(0, 0, 6, nullptr, 0);
  WriteRow(1, 0, 128, nullptr, 0);
  WriteRow(4, 100, 80, nullptr, 0);
  return 0;
}
