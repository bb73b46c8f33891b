#include "obsfm/testing/database_contents.h"

#include <sqlite3.h>

#include <stdexcept>
#include <vector>

namespace obsfm {
namespace {

// Every row of a table ordered by its key, each column as type and bytes.
std::vector<std::string> Rows(const std::string& path,
                              const std::string& table) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) !=
      SQLITE_OK) {
    sqlite3_close(db);
    throw std::runtime_error("cannot open " + path);
  }
  sqlite3_stmt* statement = nullptr;
  const std::string sql = "SELECT * FROM " + table + " ORDER BY 1";
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &statement, nullptr) !=
      SQLITE_OK) {
    sqlite3_close(db);
    throw std::runtime_error(path + ": no table " + table);
  }
  std::vector<std::string> rows;
  while (sqlite3_step(statement) == SQLITE_ROW) {
    std::string row;
    for (int c = 0; c < sqlite3_column_count(statement); ++c) {
      row += std::to_string(sqlite3_column_type(statement, c)) + ":";
      const void* bytes = sqlite3_column_blob(statement, c);
      const int size = sqlite3_column_bytes(statement, c);
      if (bytes) row.append(static_cast<const char*>(bytes), size);
      row += "|" + std::to_string(size) + ";";
    }
    rows.push_back(std::move(row));
  }
  sqlite3_finalize(statement);
  sqlite3_close(db);
  return rows;
}

}  // namespace

std::string DatabaseDifference(const std::string& path_a,
                               const std::string& path_b) {
  for (const char* table : {"cameras", "images", "keypoints", "descriptors",
                            "matches", "two_view_geometries"}) {
    const std::vector<std::string> a = Rows(path_a, table);
    const std::vector<std::string> b = Rows(path_b, table);
    if (a.size() != b.size()) {
      return std::string(table) + ": " + std::to_string(a.size()) +
             " rows against " + std::to_string(b.size());
    }
    for (size_t i = 0; i < a.size(); ++i) {
      if (a[i] != b[i]) {
        return std::string(table) + ": row " + std::to_string(i + 1) +
               " (by key) differs";
      }
    }
  }
  return "";
}

}  // namespace obsfm
