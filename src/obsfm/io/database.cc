#include "obsfm/io/database.h"

#include <fmt/format.h>
#include <sqlite3.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <tuple>

#include "obsfm/geometry/rolling_shutter.h"
#include "obsfm/io/sqlite_statement.h"
#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"

namespace obsfm {
namespace {

using sqlite::BindMatrix;
using sqlite::ReadMatrix;
using sqlite::Statement;

// The row count of a keypoints, descriptors or matches row, checked
// against its columns and its blob: a count that does not fit the blob
// (negative, huge, or more than it holds) is bad input named by the row,
// never an allocation.
size_t CheckedRows(const Statement& s, const std::string& path,
                   const std::string& what, int64_t rows, int64_t cols,
                   int data_col, size_t value_bytes) {
  const size_t bytes = s.Bytes(data_col);
  if (rows < 0 || cols <= 0 ||
      static_cast<uint64_t>(rows) > bytes / value_bytes / cols ||
      static_cast<size_t>(rows) * cols * value_bytes != bytes) {
    throw InputError(path, 0,
                     fmt::format("{}: rows={}, cols={} do not fit its blob "
                                 "of {} bytes",
                                 what, rows, cols, bytes));
  }
  return static_cast<size_t>(rows);
}

}  // namespace

Database Database::Open(const std::string& path,
                        std::optional<DatabaseSchema> schema) {
  // SQLite takes these for a database in memory, or a URI whose options
  // may say so: each would report work done and keep none of it.
  if (path.empty() || path == ":memory:" || path.rfind("file:", 0) == 0) {
    throw InputError(EchoText(path, 200), 0,
                     "is no database file (SQLite would keep it in memory, or "
                     "read it as a URI): give a file path");
  }
  Database database;
  database.path_ = path;
  if (sqlite3_open_v2(
          path.c_str(), &database.db_,
          SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
          nullptr) != SQLITE_OK) {
    const std::string message =
        database.db_ ? sqlite3_errmsg(database.db_) : "out of memory";
    throw std::runtime_error(path + ": cannot open database: " + message);
  }
  sqlite3_busy_timeout(database.db_, 60000);
  // The first read of the file: a file that is not SQLite is bad input.
  if (sqlite3_exec(database.db_, "PRAGMA schema_version;", nullptr, nullptr,
                   nullptr) != SQLITE_OK) {
    const int code = sqlite3_errcode(database.db_);
    const std::string message = sqlite3_errmsg(database.db_);
    if (code == SQLITE_NOTADB || code == SQLITE_CORRUPT) {
      throw InputError(
          path, 0,
          "is not a database (COLMAP's is an SQLite file): " + message);
    }
    throw std::runtime_error(path + ": cannot read database: " + message);
  }
  database.Execute("PRAGMA foreign_keys = ON;");
  const std::optional<DatabaseLayout> found =
      ReadDatabaseLayout(database.db_, path);
  if (!found) {
    const DatabaseSchema new_schema =
        schema.value_or(DatabaseSchema::kColmap38);
    database.Execute(SchemaSql(new_schema));
    database.layout_ = LayoutOf(new_schema);
  } else if (schema && *schema != found->schema) {
    throw InputError(
        path, 0,
        fmt::format("is a COLMAP {} database, not the {} that "
                    "--database-schema asks for: obsfm continues a database "
                    "in its own schema (leave the flag out, or give another "
                    "database)",
                    DatabaseSchemaName(found->schema),
                    DatabaseSchemaName(*schema)));
  } else {
    database.layout_ = *found;
  }
  // obsfm's tables, all there already: no look for them on every read.
  database.own_tables_ = std::all_of(
      kOwnTables.begin(), kOwnTables.end(),
      [&](const KeyValueTable* t) { return database.HasTable(t->name); });
  return database;
}

bool Database::UsesFrames() const {
  return layout_.rigs_and_frames &&
         (layout_.schema == DatabaseSchema::kColmap4 || HasRows("frames"));
}

bool Database::HasTable(const std::string& table) const {
  Statement s(db_,
              Prepare("SELECT 1 FROM sqlite_master WHERE type = 'table' AND "
                      "name = ?;"),
              path_);
  s.Bind(1, table);
  return s.Step();
}

// Beside COLMAP's tables (which COLMAP leaves alone): what obsfm keeps of
// its own.
void Database::EnsureOwnTables() {
  if (own_tables_) return;
  for (const KeyValueTable* t : kOwnTables) {
    Execute(
        fmt::format("CREATE TABLE IF NOT EXISTS {} ({} TEXT PRIMARY KEY "
                    "NOT NULL, {} TEXT NOT NULL);",
                    t->name, t->key, t->value));
  }
  own_tables_ = true;
}

Database Database::OpenExisting(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(path, 0, "database not found");
  }
  if (std::filesystem::file_size(path, ec) == 0) {
    throw InputError(path, 0,
                     "is empty (0 bytes), not a database: give the one that "
                     "extract (or COLMAP) wrote");
  }
  sqlite3* db = nullptr;
  const int opened =
      sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  int has_images = 0;
  const int rc =
      opened != SQLITE_OK
          ? opened
          : sqlite3_exec(
                db,
                "SELECT 1 FROM sqlite_master WHERE type = 'table' AND "
                "name = 'images';",
                [](void* found, int, char**, char**) {
                  *static_cast<int*>(found) = 1;
                  return 0;
                },
                &has_images, nullptr);
  const std::string message = db ? sqlite3_errmsg(db) : "out of memory";
  sqlite3_close_v2(db);
  if (rc == SQLITE_NOTADB || rc == SQLITE_CORRUPT) {
    throw InputError(
        path, 0, "is not a database (COLMAP's is an SQLite file): " + message);
  }
  if (rc != SQLITE_OK) {
    throw std::runtime_error(path + ": cannot read database: " + message);
  }
  if (!has_images) {
    throw InputError(path, 0,
                     "is an SQLite file without COLMAP's tables (no images "
                     "table): give the database that extract (or COLMAP) "
                     "wrote");
  }
  return Open(path);
}

// obsfm's key-value tables: obsfm_info (key, value), obsfm_image_files
// (name, fingerprint), obsfm_image_backends (name, backend) and
// obsfm_skipped_images (name, reason).
std::optional<std::string> Database::ReadValue(const KeyValueTable& t,
                                               const std::string& key) const {
  if (!own_tables_ && !HasTable(t.name)) return std::nullopt;
  Statement s(db_,
              Prepare(fmt::format("SELECT {} FROM {} WHERE {} = ?;", t.value,
                                  t.name, t.key)),
              path_);
  s.Bind(1, key);
  if (!s.Step()) return std::nullopt;
  return s.Text(0);
}

void Database::WriteValue(const KeyValueTable& t, const std::string& key,
                          const std::string& value) {
  EnsureOwnTables();
  Statement s(db_,
              Prepare(fmt::format("INSERT OR REPLACE INTO {}({}, {}) VALUES "
                                  "(?, ?);",
                                  t.name, t.key, t.value)),
              path_);
  s.Bind(1, key);
  s.Bind(2, value);
  s.Step();
}

void Database::EraseValue(const KeyValueTable& t, const std::string& key) {
  if (!own_tables_ && !HasTable(t.name)) return;
  Statement s(
      db_, Prepare(fmt::format("DELETE FROM {} WHERE {} = ?;", t.name, t.key)),
      path_);
  s.Bind(1, key);
  s.Step();
}

const Database::KeyValueTable Database::kInfoTable = {"obsfm_info", "key",
                                                      "value"};
const Database::KeyValueTable Database::kImageFilesTable = {
    "obsfm_image_files", "name", "fingerprint"};
const Database::KeyValueTable Database::kImageBackendsTable = {
    "obsfm_image_backends", "name", "backend"};
const Database::KeyValueTable Database::kSkippedImagesTable = {
    "obsfm_skipped_images", "name", "reason"};
const Database::KeyValueTable Database::kCameraReadoutsTable = {
    "obsfm_camera_readouts", "camera_id", "readout"};
const Database::KeyValueTable Database::kPriorRotationsTable = {
    "obsfm_prior_rotations", "image_id", "rotation"};
const std::array<const Database::KeyValueTable*, 6> Database::kOwnTables = {
    &kInfoTable,          &kImageFilesTable,     &kImageBackendsTable,
    &kSkippedImagesTable, &kCameraReadoutsTable, &kPriorRotationsTable};

std::map<std::string, std::string> Database::ReadValues(
    const KeyValueTable& t) const {
  if (!own_tables_ && !HasTable(t.name)) return {};
  Statement s(
      db_,
      Prepare(fmt::format("SELECT {}, {} FROM {};", t.key, t.value, t.name)),
      path_);
  std::map<std::string, std::string> values;
  while (s.Step()) values[s.Text(0)] = s.Text(1);
  return values;
}

std::optional<std::string> Database::ReadInfo(const std::string& key) const {
  return ReadValue(kInfoTable, key);
}

void Database::WriteInfo(const std::string& key, const std::string& value) {
  WriteValue(kInfoTable, key, value);
}

std::string Database::ReadImageFingerprint(const std::string& name) const {
  return ReadValue(kImageFilesTable, name).value_or("");
}

void Database::WriteImageFingerprint(const std::string& name,
                                     const std::string& fingerprint) {
  WriteValue(kImageFilesTable, name, fingerprint);
}

std::map<std::string, std::string> Database::ReadImageBackends() const {
  return ReadValues(kImageBackendsTable);
}

void Database::WriteImageBackend(const std::string& name,
                                 const std::string& backend) {
  WriteValue(kImageBackendsTable, name, backend);
}

std::map<std::string, std::string> Database::ReadSkippedImages() const {
  return ReadValues(kSkippedImagesTable);
}

void Database::WriteSkippedImage(const std::string& name,
                                 const std::string& why) {
  WriteValue(kSkippedImagesTable, name, why);
}

void Database::ClearSkippedImage(const std::string& name) {
  EraseValue(kSkippedImagesTable, name);
}

// A row holds "SECONDS SOURCE"; one that does not parse (edited by hand) is
// an error naming the database and the camera, not a global shutter.
std::map<int64_t, Database::CameraReadout> Database::ReadCameraReadouts()
    const {
  std::map<int64_t, CameraReadout> readouts;
  for (const auto& [key, value] : ReadValues(kCameraReadoutsTable)) {
    const size_t space = value.find(' ');
    int64_t id = 0;
    const auto [end, ec] =
        std::from_chars(key.data(), key.data() + key.size(), id);
    const bool id_ok = ec == std::errc() && end == key.data() + key.size();
    const auto seconds = ParseFiniteDouble(value.substr(0, space));
    if (!id_ok || !seconds || space == std::string::npos || *seconds < 0 ||
        *seconds > kMaxReadoutS) {
      throw InputError(
          path_, 0,
          fmt::format("obsfm_camera_readouts: camera {} has "
                      "readout \"{}\", not \"SECONDS SOURCE\" "
                      "with SECONDS in [0, {}]",
                      EchoText(key, 40), EchoText(value, 60), kMaxReadoutS));
    }
    readouts[id] = {*seconds, value.substr(space + 1)};
  }
  return readouts;
}

void Database::WriteCameraReadout(int64_t camera_id,
                                  const CameraReadout& readout) {
  WriteValue(kCameraReadoutsTable, std::to_string(camera_id),
             fmt::format("{:.17g} {}", readout.readout_s, readout.source));
}

Database::Database(Database&& other) noexcept
    : db_(other.db_),
      path_(std::move(other.path_)),
      layout_(other.layout_),
      own_tables_(other.own_tables_) {
  other.db_ = nullptr;
}

Database& Database::operator=(Database&& other) noexcept {
  if (this != &other) {
    Close();
    db_ = other.db_;
    path_ = std::move(other.path_);
    layout_ = other.layout_;
    own_tables_ = other.own_tables_;
    other.db_ = nullptr;
  }
  return *this;
}

Database::~Database() { Close(); }

void Database::Close() {
  if (db_) sqlite3_close_v2(db_);
  db_ = nullptr;
}

void Database::Execute(const std::string& sql) const {
  char* error = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
    const std::string message = error ? error : "unknown error";
    sqlite3_free(error);
    throw std::runtime_error(path_ + ": SQLite: " + message);
  }
}

sqlite3_stmt* Database::Prepare(const std::string& sql) const {
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
    throw std::runtime_error(path_ + ": SQLite: " + sqlite3_errmsg(db_));
  }
  return stmt;
}

uint64_t Database::PairId(int64_t image_id1, int64_t image_id2) {
  return ImagePairId(image_id1, image_id2);
}

std::pair<int64_t, int64_t> Database::ImagePair(uint64_t pair_id) {
  return ImagesOfPairId(pair_id);
}

int64_t Database::WriteCamera(const DbCamera& camera) {
  Statement s(db_,
              Prepare("INSERT INTO cameras(camera_id, model, width, height, "
                      "params, prior_focal_length) VALUES(?, ?, ?, ?, ?, ?);"),
              path_);
  if (camera.camera_id >= 0) s.Bind(1, camera.camera_id);  // else NULL: new id
  s.Bind(2, static_cast<int64_t>(camera.model));
  s.Bind(3, static_cast<int64_t>(camera.width));
  s.Bind(4, static_cast<int64_t>(camera.height));
  s.BindBlob(5, camera.params.data(), sizeof(double) * camera.params.size());
  s.Bind(6, static_cast<int64_t>(camera.prior_focal_length ? 1 : 0));
  s.Step();
  return sqlite3_last_insert_rowid(db_);
}

void Database::UpdateCamera(const DbCamera& camera) {
  Statement s(
      db_,
      Prepare("UPDATE cameras SET model = ?, width = ?, height = ?, "
              "params = ?, prior_focal_length = ? WHERE camera_id = ?;"),
      path_);
  s.Bind(1, static_cast<int64_t>(camera.model));
  s.Bind(2, static_cast<int64_t>(camera.width));
  s.Bind(3, static_cast<int64_t>(camera.height));
  s.BindBlob(4, camera.params.data(), sizeof(double) * camera.params.size());
  s.Bind(5, static_cast<int64_t>(camera.prior_focal_length ? 1 : 0));
  s.Bind(6, camera.camera_id);
  s.Step();
  if (sqlite3_changes(db_) != 1) {
    throw std::runtime_error(
        fmt::format("{}: no camera {} to update", path_, camera.camera_id));
  }
}

std::vector<DbCamera> Database::ReadCameras() const {
  Statement s(db_,
              Prepare("SELECT camera_id, model, width, height, params, "
                      "prior_focal_length FROM cameras ORDER BY camera_id;"),
              path_);
  std::vector<DbCamera> cameras;
  while (s.Step()) {
    DbCamera c;
    c.camera_id = s.Int(0);
    c.model = static_cast<int>(s.Int(1));
    // A camera no image can have, or parameters that are no numbers, is
    // the file's fault, not a model to export.
    const int64_t width = s.Int(2), height = s.Int(3);
    if (width <= 0 || height <= 0 || width > 1000000 || height > 1000000) {
      throw InputError(
          path_, 0,
          fmt::format("camera {} is {} x {} px", c.camera_id, width, height));
    }
    c.width = static_cast<int>(width);
    c.height = static_cast<int>(height);
    c.params.resize(s.Bytes(4) / sizeof(double));
    s.Blob(4, c.params.data(), c.params.size());
    for (const double p : c.params) {
      if (!std::isfinite(p)) {
        throw InputError(
            path_, 0,
            fmt::format("camera {} has a parameter {}", c.camera_id, p));
      }
    }
    c.prior_focal_length = s.Int(5) != 0;
    cameras.push_back(c);
  }
  return cameras;
}

int64_t Database::WriteImage(const DbImage& image) {
  CheckImageId(std::max<int64_t>(image.image_id, 0));
  // The first image makes a new database obsfm's: its prior columns hold
  // ENU metres, not COLMAP's GPS.
  const bool first = layout_.image_prior_columns &&
                     !ReadInfo(kPriorPositionsKey) && !HasRows("images");
  const bool columns = layout_.image_prior_columns;
  Statement s(db_,
              Prepare(columns ? "INSERT INTO images(image_id, name, camera_id, "
                                "prior_qw, prior_qx, prior_qy, prior_qz, "
                                "prior_tx, prior_ty, prior_tz) VALUES(?, ?, "
                                "?, ?, ?, ?, ?, ?, ?, ?);"
                              : "INSERT INTO images(image_id, name, "
                                "camera_id) VALUES(?, ?, ?);"),
              path_);
  if (image.image_id >= 0) s.Bind(1, image.image_id);
  s.Bind(2, image.name);
  s.Bind(3, image.camera_id);
  if (columns) {
    for (int k = 0; k < 4; ++k) s.Bind(4 + k, image.prior_q[k]);
    for (int k = 0; k < 3; ++k) s.Bind(8 + k, image.prior_t[k]);
  }
  s.Step();
  const int64_t id = sqlite3_last_insert_rowid(db_);
  if (first) WriteInfo(kPriorPositionsKey, kPriorPositionsLocalEnu);
  if (layout_.rigs_and_frames && image.prior_t.allFinite()) {
    WritePosePrior(image, id);
  }
  if (!layout_.image_prior_columns && image.prior_q.allFinite()) {
    WriteValue(
        kPriorRotationsTable, std::to_string(id),
        fmt::format("{:.17g} {:.17g} {:.17g} {:.17g}", image.prior_q[0],
                    image.prior_q[1], image.prior_q[2], image.prior_q[3]));
  }
  return id;
}

namespace {

DbImage ImageFromRow(const Statement& s, bool prior_columns) {
  DbImage image;
  image.image_id = s.Int(0);
  image.name = s.Text(1);
  image.camera_id = s.Int(2);
  if (prior_columns) {
    for (int k = 0; k < 4; ++k) image.prior_q[k] = s.Real(3 + k);
    for (int k = 0; k < 3; ++k) image.prior_t[k] = s.Real(7 + k);
  }
  return image;
}

std::string ImageColumns(bool prior_columns) {
  return prior_columns ? "SELECT image_id, name, camera_id, prior_qw, "
                         "prior_qx, prior_qy, prior_qz, prior_tx, prior_ty, "
                         "prior_tz FROM images"
                       : "SELECT image_id, name, camera_id FROM images";
}

}  // namespace

std::optional<DbImage> Database::ReadImage(const std::string& name) const {
  Statement s(
      db_,
      Prepare(ImageColumns(layout_.image_prior_columns) + " WHERE name = ?;"),
      path_);
  s.Bind(1, name);
  if (!s.Step()) return std::nullopt;
  std::vector<DbImage> one = {ImageFromRow(s, layout_.image_prior_columns)};
  if (layout_.rigs_and_frames) ReadPriorsAndFrames(&one);
  return one.front();
}

std::vector<DbImage> Database::ReadImages() const {
  Statement s(db_,
              Prepare(ImageColumns(layout_.image_prior_columns) +
                      " ORDER BY image_id;"),
              path_);
  std::vector<DbImage> images;
  while (s.Step())
    images.push_back(ImageFromRow(s, layout_.image_prior_columns));
  // Every reader looks the camera up: a dangling id is the file's fault.
  Statement orphan(db_,
                   Prepare("SELECT name, camera_id FROM images WHERE "
                           "camera_id NOT IN (SELECT camera_id FROM cameras) "
                           "ORDER BY image_id LIMIT 1;"),
                   path_);
  if (orphan.Step()) {
    throw InputError(
        path_, 0,
        fmt::format("image \"{}\" names camera {}, which the cameras table "
                    "does not hold",
                    EchoText(orphan.Text(0), 200), orphan.Int(1)));
  }
  if (layout_.rigs_and_frames) ReadPriorsAndFrames(&images);
  return images;
}

namespace {

bool RowExists(sqlite3* db, const std::string& path, const std::string& sql,
               int64_t key) {
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
    throw std::runtime_error(path + ": SQLite: " + sqlite3_errmsg(db));
  }
  Statement s(db, stmt, path);
  s.Bind(1, key);
  return s.Step();
}

}  // namespace

bool Database::HasKeypoints(int64_t image_id) const {
  return RowExists(db_, path_, "SELECT 1 FROM keypoints WHERE image_id = ?;",
                   image_id);
}

bool Database::HasDescriptors(int64_t image_id) const {
  return RowExists(db_, path_, "SELECT 1 FROM descriptors WHERE image_id = ?;",
                   image_id);
}

void Database::WriteKeypoints(int64_t image_id,
                              const FeatureKeypoints& keypoints) {
  static_assert(sizeof(FeatureKeypoint) == 6 * sizeof(float));
  Statement s(db_,
              Prepare("INSERT OR REPLACE INTO keypoints(image_id, rows, cols, "
                      "data) VALUES(?, ?, 6, ?);"),
              path_);
  s.Bind(1, image_id);
  s.Bind(2, static_cast<int64_t>(keypoints.size()));
  s.BindBlob(3, keypoints.data(), keypoints.size() * sizeof(FeatureKeypoint));
  s.Step();
}

FeatureKeypoints Database::ReadKeypoints(int64_t image_id) const {
  Statement s(
      db_,
      Prepare("SELECT rows, cols, data FROM keypoints WHERE image_id = ?;"),
      path_);
  s.Bind(1, image_id);
  if (!s.Step()) return {};
  const std::string what = fmt::format("keypoints of image {}", image_id);
  const int64_t cols = s.Int(1);
  // COLMAP's layouts: x y; x y scale orientation; x y and the affine shape.
  if (cols != 2 && cols != 4 && cols != 6) {
    throw InputError(
        path_, 0,
        fmt::format("{}: {} columns (COLMAP writes 2, 4 or 6)", what, cols));
  }
  const size_t rows =
      CheckedRows(s, path_, what, s.Int(0), cols, 2, sizeof(float));
  std::vector<float> data(rows * cols);
  s.Blob(2, data.data(), data.size());
  for (size_t i = 0; i < data.size(); ++i) {
    if (!std::isfinite(data[i])) {
      throw InputError(
          path_, 0,
          fmt::format("{}: keypoint {} holds {}", what, i / cols, data[i]));
    }
  }
  FeatureKeypoints keypoints(rows);
  for (size_t r = 0; r < rows; ++r) {
    const float* p = &data[r * cols];
    if (cols == 6) {
      keypoints[r] = {p[0], p[1], p[2], p[3], p[4], p[5]};
    } else if (cols == 4) {
      keypoints[r] =
          FeatureKeypoint::FromScaleOrientation(p[0], p[1], p[2], p[3]);
    } else {
      keypoints[r] = FeatureKeypoint{p[0], p[1], 1, 0, 0, 1};
    }
  }
  return keypoints;
}

void Database::WriteDescriptors(int64_t image_id,
                                const FeatureDescriptors& descriptors) {
  // COLMAP 4 types them; obsfm's are SIFT.
  Statement s(db_,
              Prepare(layout_.typed_descriptors
                          ? "INSERT OR REPLACE INTO descriptors(image_id, "
                            "rows, cols, data, type) VALUES(?, ?, 128, ?, 0);"
                          : "INSERT OR REPLACE INTO descriptors(image_id, "
                            "rows, cols, data) VALUES(?, ?, 128, ?);"),
              path_);
  s.Bind(1, image_id);
  s.Bind(2, static_cast<int64_t>(descriptors.rows()));
  s.BindBlob(3, descriptors.data(), descriptors.size());
  s.Step();
}

FeatureDescriptors Database::ReadDescriptors(int64_t image_id) const {
  Statement s(db_,
              Prepare(layout_.typed_descriptors
                          ? "SELECT rows, cols, data, type FROM descriptors "
                            "WHERE image_id = ?;"
                          : "SELECT rows, cols, data FROM descriptors WHERE "
                            "image_id = ?;"),
              path_);
  s.Bind(1, image_id);
  if (!s.Step()) return FeatureDescriptors(0, 128);
  const std::string what = fmt::format("descriptors of image {}", image_id);
  if (layout_.typed_descriptors && s.Int(3) != kDescriptorTypeSift) {
    throw InputError(
        path_, 0,
        fmt::format("{}: {} descriptors, not SIFT (obsfm matches SIFT "
                    "descriptors only: extract SIFT features, with COLMAP's "
                    "--FeatureExtraction.type SIFT or obsfm's extract)",
                    what, DescriptorTypeName(static_cast<int>(s.Int(3)))));
  }
  if (s.Int(1) != 128) {
    throw InputError(
        path_, 0,
        fmt::format("{}: {} columns, not SIFT's 128", what, s.Int(1)));
  }
  const size_t rows = CheckedRows(s, path_, what, s.Int(0), 128, 2, 1);
  FeatureDescriptors descriptors(rows, 128);
  s.Blob(2, descriptors.data(), descriptors.size());
  return descriptors;
}

namespace {

// Matches as stored for the ordered pair (id1 < id2).
std::vector<uint32_t> OrderedMatchData(int64_t id1, int64_t id2,
                                       const FeatureMatches& matches) {
  std::vector<uint32_t> data;
  data.reserve(matches.size() * 2);
  const bool swap = id1 > id2;
  for (const FeatureMatch& m : matches) {
    data.push_back(swap ? m.idx2 : m.idx1);
    data.push_back(swap ? m.idx1 : m.idx2);
  }
  return data;
}

FeatureMatches MatchesFromData(int64_t id1, int64_t id2, const Statement& s,
                               const std::string& path, const char* table,
                               int rows_col, int data_col) {
  const size_t rows = CheckedRows(
      s, path, fmt::format("{} of images {} and {}", table, id1, id2),
      s.Int(rows_col), 2, data_col, sizeof(uint32_t));
  std::vector<uint32_t> data(rows * 2);
  s.Blob(data_col, data.data(), data.size());
  FeatureMatches matches(rows);
  const bool swap = id1 > id2;
  for (size_t r = 0; r < rows; ++r) {
    matches[r] = swap ? FeatureMatch{data[2 * r + 1], data[2 * r]}
                      : FeatureMatch{data[2 * r], data[2 * r + 1]};
  }
  return matches;
}

}  // namespace

bool Database::HasMatches(int64_t id1, int64_t id2) const {
  return RowExists(db_, path_, "SELECT 1 FROM matches WHERE pair_id = ?;",
                   static_cast<int64_t>(PairId(id1, id2)));
}

void Database::WriteMatches(int64_t id1, int64_t id2,
                            const FeatureMatches& matches) {
  Statement s(db_,
              Prepare("INSERT OR REPLACE INTO matches(pair_id, rows, cols, "
                      "data) VALUES(?, ?, 2, ?);"),
              path_);
  const std::vector<uint32_t> data = OrderedMatchData(id1, id2, matches);
  s.Bind(1, static_cast<int64_t>(PairId(id1, id2)));
  s.Bind(2, static_cast<int64_t>(matches.size()));
  s.BindBlob(3, data.data(), data.size() * sizeof(uint32_t));
  s.Step();
}

FeatureMatches Database::ReadMatches(int64_t id1, int64_t id2) const {
  Statement s(db_, Prepare("SELECT rows, data FROM matches WHERE pair_id = ?;"),
              path_);
  s.Bind(1, static_cast<int64_t>(PairId(id1, id2)));
  if (!s.Step()) return {};
  return MatchesFromData(id1, id2, s, path_, "matches", 0, 1);
}

bool Database::HasTwoViewGeometry(int64_t id1, int64_t id2) const {
  return RowExists(db_, path_,
                   "SELECT 1 FROM two_view_geometries WHERE pair_id = ?;",
                   static_cast<int64_t>(PairId(id1, id2)));
}

void Database::WriteTwoViewGeometry(int64_t id1, int64_t id2,
                                    const TwoViewGeometry& g) {
  Statement s(db_,
              Prepare("INSERT OR REPLACE INTO two_view_geometries(pair_id, "
                      "rows, cols, data, config, F, E, H, qvec, tvec) "
                      "VALUES(?, ?, 2, ?, ?, ?, ?, ?, ?, ?);"),
              path_);
  const std::vector<uint32_t> data =
      OrderedMatchData(id1, id2, g.inlier_matches);
  // Geometry is stored for the ordered pair: swap means inverting it.
  const bool swap = id1 > id2;
  s.Bind(1, static_cast<int64_t>(PairId(id1, id2)));
  s.Bind(2, static_cast<int64_t>(g.inlier_matches.size()));
  s.BindBlob(3, data.data(), data.size() * sizeof(uint32_t));
  s.Bind(4, static_cast<int64_t>(g.config));
  BindMatrix(s, 5, Eigen::Matrix3d(swap ? g.F.transpose() : g.F));
  BindMatrix(s, 6, Eigen::Matrix3d(swap ? g.E.transpose() : g.E));
  BindMatrix(s, 7,
             Eigen::Matrix3d(swap ? Eigen::Matrix3d(g.H.inverse()) : g.H));
  if (swap) {
    // Inverse relative pose: q^-1, -R^T t.
    const Eigen::Quaterniond q(g.qvec[0], g.qvec[1], g.qvec[2], g.qvec[3]);
    const Eigen::Quaterniond qi = q.conjugate();
    const Eigen::Vector3d ti = -(qi * g.tvec);
    BindMatrix(s, 8, Eigen::Vector4d(qi.w(), qi.x(), qi.y(), qi.z()));
    BindMatrix(s, 9, ti);
  } else {
    BindMatrix(s, 8, g.qvec);
    BindMatrix(s, 9, g.tvec);
  }
  s.Step();
}

TwoViewGeometry Database::ReadTwoViewGeometry(int64_t id1, int64_t id2) const {
  Statement s(db_,
              Prepare("SELECT rows, data, config, F, E, H, qvec, tvec FROM "
                      "two_view_geometries WHERE pair_id = ?;"),
              path_);
  s.Bind(1, static_cast<int64_t>(PairId(id1, id2)));
  TwoViewGeometry g;
  if (!s.Step()) return g;
  g.inlier_matches =
      MatchesFromData(id1, id2, s, path_, "two-view geometry", 0, 1);
  g.config = TwoViewConfigFromCode(s.Int(2));
  g.F = ReadMatrix<Eigen::Matrix3d>(s, 3);
  g.E = ReadMatrix<Eigen::Matrix3d>(s, 4);
  g.H = ReadMatrix<Eigen::Matrix3d>(s, 5);
  g.qvec = ReadMatrix<Eigen::Matrix<double, 4, 1>>(s, 6);
  g.tvec = ReadMatrix<Eigen::Matrix<double, 3, 1>>(s, 7);
  if (id1 > id2) {
    g.F.transposeInPlace();
    g.E.transposeInPlace();
    g.H = g.H.inverse().eval();
    const Eigen::Quaterniond q(g.qvec[0], g.qvec[1], g.qvec[2], g.qvec[3]);
    const Eigen::Quaterniond qi = q.conjugate();
    g.tvec = -(qi * g.tvec);
    g.qvec = Eigen::Vector4d(qi.w(), qi.x(), qi.y(), qi.z());
  }
  return g;
}

std::vector<VerifiedPair> Database::ReadVerifiedPairs() const {
  Statement s(db_,
              Prepare("SELECT pair_id, rows, data, config FROM "
                      "two_view_geometries ORDER BY pair_id;"),
              path_);
  std::vector<VerifiedPair> pairs;
  while (s.Step()) {
    VerifiedPair p;
    std::tie(p.image_id1, p.image_id2) =
        ImagePair(static_cast<uint64_t>(s.Int(0)));
    p.inlier_matches = MatchesFromData(p.image_id1, p.image_id2, s, path_,
                                       "two-view geometry", 1, 2);
    p.config = TwoViewConfigFromCode(s.Int(3));
    pairs.push_back(std::move(p));
  }
  return pairs;
}

bool Database::HasRows(const std::string& table) const {
  Statement s(db_, Prepare("SELECT 1 FROM " + table + " LIMIT 1;"), path_);
  return s.Step();
}

size_t Database::NumRows(const std::string& table) const {
  Statement s(db_, Prepare("SELECT COUNT(*) FROM " + table + ";"), path_);
  s.Step();
  return static_cast<size_t>(s.Int(0));
}

size_t Database::DeletePairsNotIn(const std::set<uint64_t>& keep) {
  std::set<uint64_t> stored;
  for (const char* table : {"matches", "two_view_geometries"}) {
    Statement s(db_, Prepare(std::string("SELECT pair_id FROM ") + table + ";"),
                path_);
    while (s.Step()) stored.insert(static_cast<uint64_t>(s.Int(0)));
  }
  size_t removed = 0;
  DatabaseTransaction transaction(*this);
  for (const uint64_t id : stored) {
    if (keep.count(id)) continue;
    Execute(fmt::format("DELETE FROM matches WHERE pair_id = {};", id));
    Execute(
        fmt::format("DELETE FROM two_view_geometries WHERE pair_id = {};", id));
    ++removed;
  }
  transaction.Commit();
  return removed;
}

void Database::DeleteAllMatches() {
  Execute("DELETE FROM matches;");
  Execute("DELETE FROM two_view_geometries;");
}

void Database::BeginTransaction() { Execute("BEGIN TRANSACTION;"); }
void Database::Commit() { Execute("COMMIT;"); }
void Database::Rollback() { Execute("ROLLBACK;"); }

DatabaseTransaction::DatabaseTransaction(Database& database)
    : database_(database) {
  database_.BeginTransaction();
}

DatabaseTransaction::~DatabaseTransaction() {
  if (!done_) {
    try {
      database_.Rollback();
    } catch (...) {
      // Nothing else to do while unwinding.
    }
  }
}

void DatabaseTransaction::Commit() {
  database_.Commit();
  done_ = true;
}

CameraIntrinsics IntrinsicsOf(const DbCamera& camera,
                              const std::string& database_path) {
  try {
    return IntrinsicsFromColmap(camera.model, camera.params, camera.width,
                                camera.height);
  } catch (const std::runtime_error& e) {
    throw InputError(database_path, 0,
                     fmt::format("camera {}: {}", camera.camera_id, e.what()));
  }
}

}  // namespace obsfm
