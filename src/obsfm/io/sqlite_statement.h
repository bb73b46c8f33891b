#pragma once

// A prepared SQLite statement and COLMAP's blob layouts, shared by the
// database's files (not part of the library's interface).

#include <fmt/format.h>
#include <sqlite3.h>

#include <Eigen/Core>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "obsfm/util/error.h"

namespace obsfm::sqlite {

// A prepared statement, finalized on scope exit.
class Statement {
 public:
  Statement(sqlite3* db, sqlite3_stmt* stmt, const std::string& path)
      : db_(db), stmt_(stmt), path_(path) {}
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  void Check(int rc) const {
    if (rc != SQLITE_OK && rc != SQLITE_ROW && rc != SQLITE_DONE) {
      throw std::runtime_error(path_ + ": SQLite: " + sqlite3_errmsg(db_));
    }
  }
  void Bind(int i, int64_t v) { Check(sqlite3_bind_int64(stmt_, i, v)); }
  void Bind(int i, double v) {
    Check(std::isnan(v) ? sqlite3_bind_null(stmt_, i)
                        : sqlite3_bind_double(stmt_, i, v));
  }
  void Bind(int i, const std::string& v) {
    Check(sqlite3_bind_text(stmt_, i, v.c_str(), static_cast<int>(v.size()),
                            SQLITE_TRANSIENT));
  }
  void BindBlob(int i, const void* data, size_t bytes) {
    Check(sqlite3_bind_blob(stmt_, i, bytes ? data : "",
                            static_cast<int>(bytes), SQLITE_TRANSIENT));
  }
  bool Step() {
    const int rc = sqlite3_step(stmt_);
    Check(rc);
    return rc == SQLITE_ROW;
  }
  int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }
  double Real(int col) const {
    return sqlite3_column_type(stmt_, col) == SQLITE_NULL
               ? std::nan("")
               : sqlite3_column_double(stmt_, col);
  }
  std::string Text(int col) const {
    const auto* p = sqlite3_column_text(stmt_, col);
    return p ? reinterpret_cast<const char*>(p) : "";
  }
  bool IsNull(int col) const {
    return sqlite3_column_type(stmt_, col) == SQLITE_NULL;
  }
  size_t Bytes(int col) const {
    return static_cast<size_t>(sqlite3_column_bytes(stmt_, col));
  }
  // Copies a blob of `count` values of T; a shorter blob is an error.
  template <class T>
  void Blob(int col, T* out, size_t count) const {
    const size_t bytes = static_cast<size_t>(sqlite3_column_bytes(stmt_, col));
    if (bytes < count * sizeof(T)) {
      throw InputError(path_, 0,
                       fmt::format("a {} blob of {} bytes where {} are due",
                                   sqlite3_column_name(stmt_, col), bytes,
                                   count * sizeof(T)));
    }
    if (count)
      std::memcpy(out, sqlite3_column_blob(stmt_, col), count * sizeof(T));
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_;
  const std::string& path_;
};

// COLMAP stores matrices row-major (vectors are the same either way).
template <class Matrix>
using RowMajorOf =
    Eigen::Matrix<double, Matrix::RowsAtCompileTime, Matrix::ColsAtCompileTime,
                  Matrix::ColsAtCompileTime == 1 ? Eigen::ColMajor
                                                 : Eigen::RowMajor>;

template <class Matrix>
void BindMatrix(Statement& s, int i, const Matrix& m) {
  RowMajorOf<Matrix> row_major = m;
  s.BindBlob(i, row_major.data(), sizeof(double) * row_major.size());
}

template <class Matrix>
Matrix ReadMatrix(const Statement& s, int col) {
  RowMajorOf<Matrix> row_major;
  s.Blob(col, row_major.data(), row_major.size());
  return row_major;
}

}  // namespace obsfm::sqlite
