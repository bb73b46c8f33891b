#include "obsfm/io/database_schema.h"

#include <fmt/format.h>
#include <sqlite3.h>

#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>
#include <vector>

#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"

namespace obsfm {
namespace {

// COLMAP 3.8's schema, as `colmap database_creator` writes it.
const char* const kSchema38 = R"sql(
CREATE TABLE IF NOT EXISTS cameras   (camera_id            INTEGER  PRIMARY KEY AUTOINCREMENT  NOT NULL,    model                INTEGER                             NOT NULL,    width                INTEGER                             NOT NULL,    height               INTEGER                             NOT NULL,    params               BLOB,    prior_focal_length   INTEGER                             NOT NULL);
CREATE TABLE IF NOT EXISTS images   (image_id   INTEGER  PRIMARY KEY AUTOINCREMENT  NOT NULL,    name       TEXT                                NOT NULL UNIQUE,    camera_id  INTEGER                             NOT NULL,    prior_qw   REAL,    prior_qx   REAL,    prior_qy   REAL,    prior_qz   REAL,    prior_tx   REAL,    prior_ty   REAL,    prior_tz   REAL,CONSTRAINT image_id_check CHECK(image_id >= 0 and image_id < 2147483647),FOREIGN KEY(camera_id) REFERENCES cameras(camera_id));
CREATE UNIQUE INDEX IF NOT EXISTS index_name ON images(name);
CREATE TABLE IF NOT EXISTS keypoints   (image_id  INTEGER  PRIMARY KEY  NOT NULL,    rows      INTEGER               NOT NULL,    cols      INTEGER               NOT NULL,    data      BLOB,FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);
CREATE TABLE IF NOT EXISTS descriptors   (image_id  INTEGER  PRIMARY KEY  NOT NULL,    rows      INTEGER               NOT NULL,    cols      INTEGER               NOT NULL,    data      BLOB,FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);
CREATE TABLE IF NOT EXISTS matches   (pair_id  INTEGER  PRIMARY KEY  NOT NULL,    rows     INTEGER               NOT NULL,    cols     INTEGER               NOT NULL,    data     BLOB);
CREATE TABLE IF NOT EXISTS two_view_geometries   (pair_id  INTEGER  PRIMARY KEY  NOT NULL,    rows     INTEGER               NOT NULL,    cols     INTEGER               NOT NULL,    data     BLOB,    config   INTEGER               NOT NULL,    F        BLOB,    E        BLOB,    H        BLOB,    qvec     BLOB,    tvec     BLOB);
)sql";

// COLMAP 4.1's, as its `colmap database_creator` writes it.
const char* const kSchema4 = R"sql(
CREATE TABLE IF NOT EXISTS rigs   (rig_id               INTEGER  PRIMARY KEY AUTOINCREMENT  NOT NULL,    ref_sensor_id        INTEGER                             NOT NULL,    ref_sensor_type      INTEGER                             NOT NULL);
CREATE UNIQUE INDEX IF NOT EXISTS rig_ref_sensor_assignment ON    rigs(ref_sensor_id, ref_sensor_type);
CREATE TABLE IF NOT EXISTS rig_sensors   (rig_id               INTEGER                             NOT NULL,    sensor_id            INTEGER                             NOT NULL,    sensor_type          INTEGER                             NOT NULL,    sensor_from_rig      BLOB,FOREIGN KEY(rig_id) REFERENCES rigs(rig_id) ON DELETE CASCADE);
CREATE UNIQUE INDEX IF NOT EXISTS rig_sensor_assignment ON    rig_sensors(sensor_id, sensor_type);
CREATE TABLE IF NOT EXISTS cameras   (camera_id            INTEGER  PRIMARY KEY AUTOINCREMENT  NOT NULL,    model                INTEGER                             NOT NULL,    width                INTEGER                             NOT NULL,    height               INTEGER                             NOT NULL,    params               BLOB,    prior_focal_length   INTEGER                             NOT NULL);
CREATE TABLE IF NOT EXISTS frames   (frame_id             INTEGER  PRIMARY KEY AUTOINCREMENT  NOT NULL,    rig_id               INTEGER                             NOT NULL,    FOREIGN KEY(rig_id) REFERENCES rigs(rig_id) ON DELETE CASCADE);
CREATE TABLE IF NOT EXISTS frame_data   (frame_id             INTEGER                             NOT NULL,    data_id              INTEGER                             NOT NULL,    sensor_id            INTEGER                             NOT NULL,    sensor_type          INTEGER                             NOT NULL,    FOREIGN KEY(frame_id) REFERENCES frames(frame_id) ON DELETE CASCADE);
CREATE UNIQUE INDEX IF NOT EXISTS frame_sensor_assignment ON    frame_data(data_id, sensor_type);
CREATE TABLE IF NOT EXISTS images   (image_id   INTEGER  PRIMARY KEY AUTOINCREMENT  NOT NULL,    name       TEXT                                NOT NULL UNIQUE,    camera_id  INTEGER                             NOT NULL,    CONSTRAINT image_id_check CHECK(image_id >= 0 and image_id < 2147483647),    FOREIGN KEY(camera_id) REFERENCES cameras(camera_id));
CREATE UNIQUE INDEX IF NOT EXISTS index_name ON images(name);
CREATE TABLE IF NOT EXISTS pose_priors   (pose_prior_id              INTEGER  PRIMARY KEY  NOT NULL,    corr_data_id               INTEGER               NOT NULL,    corr_sensor_id             INTEGER               NOT NULL,    corr_sensor_type           INTEGER               NOT NULL,    position                   BLOB,    position_covariance        BLOB,    gravity                    BLOB,    coordinate_system          INTEGER               NOT NULL);
CREATE UNIQUE INDEX IF NOT EXISTS pose_prior_data_assignment ON    pose_priors(corr_data_id, corr_sensor_id, corr_sensor_type);
CREATE TABLE IF NOT EXISTS keypoints   (image_id  INTEGER  PRIMARY KEY  NOT NULL,    rows      INTEGER               NOT NULL,    cols      INTEGER               NOT NULL,    data      BLOB,    FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);
CREATE TABLE IF NOT EXISTS descriptors   (image_id      INTEGER  PRIMARY KEY  NOT NULL,    type          INTEGER               NOT NULL,    rows          INTEGER               NOT NULL,    cols          INTEGER               NOT NULL,    data          BLOB,    FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);
CREATE TABLE IF NOT EXISTS matches   (pair_id  INTEGER  PRIMARY KEY  NOT NULL,    rows     INTEGER               NOT NULL,    cols     INTEGER               NOT NULL,    data     BLOB);
CREATE TABLE IF NOT EXISTS two_view_geometries   (pair_id  INTEGER  PRIMARY KEY  NOT NULL,    rows     INTEGER               NOT NULL,    cols     INTEGER               NOT NULL,    data     BLOB,    config   INTEGER               NOT NULL,    F        BLOB,    E        BLOB,    H        BLOB,    qvec     BLOB,    tvec     BLOB);
)sql";

// A COLMAP table: the columns every version has, and those one version
// adds (all of a group or none).
struct TableSpec {
  const char* name;
  std::vector<std::string> columns;
  std::vector<std::string> optional_columns;
};

const std::vector<std::string> kPriorColumns = {
    "prior_qw", "prior_qx", "prior_qy", "prior_qz",
    "prior_tx", "prior_ty", "prior_tz"};

const std::vector<TableSpec>& CoreTables() {
  static const std::vector<TableSpec> tables = {
      {"cameras",
       {"camera_id", "model", "width", "height", "params",
        "prior_focal_length"},
       {}},
      {"images", {"image_id", "name", "camera_id"}, kPriorColumns},
      {"keypoints", {"image_id", "rows", "cols", "data"}, {}},
      {"descriptors", {"image_id", "rows", "cols", "data"}, {"type"}},
      {"matches", {"pair_id", "rows", "cols", "data"}, {}},
      {"two_view_geometries",
       {"pair_id", "rows", "cols", "data", "config", "F", "E", "H", "qvec",
        "tvec"},
       {}},
  };
  return tables;
}

const std::vector<TableSpec>& RigTables() {
  static const std::vector<TableSpec> tables = {
      {"rigs", {"rig_id", "ref_sensor_id", "ref_sensor_type"}, {}},
      {"rig_sensors",
       {"rig_id", "sensor_id", "sensor_type", "sensor_from_rig"},
       {}},
      {"frames", {"frame_id", "rig_id"}, {}},
      {"frame_data", {"frame_id", "data_id", "sensor_id", "sensor_type"}, {}},
      {"pose_priors",
       {"pose_prior_id", "corr_data_id", "corr_sensor_id", "corr_sensor_type",
        "position", "position_covariance", "gravity", "coordinate_system"},
       {}},
  };
  return tables;
}

// Column `col` of every row `sql` returns.
std::set<std::string> TextColumn(sqlite3* db, const std::string& path,
                                 const std::string& sql, int col) {
  std::set<std::string> values;
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
    throw std::runtime_error(path + ": SQLite: " + sqlite3_errmsg(db));
  }
  while (sqlite3_step(stmt) == SQLITE_ROW) {
    const auto* text = sqlite3_column_text(stmt, col);
    if (text) values.insert(reinterpret_cast<const char*>(text));
  }
  sqlite3_finalize(stmt);
  return values;
}

std::set<std::string> TableNames(sqlite3* db, const std::string& path) {
  return TextColumn(db, path,
                    "SELECT name FROM sqlite_master WHERE type = 'table';", 0);
}

std::set<std::string> ColumnNames(sqlite3* db, const std::string& path,
                                  const std::string& table) {
  return TextColumn(db, path, "PRAGMA table_info(\"" + table + "\");", 1);
}

// What of `table`'s columns does not fit `spec`, appended to `misfits`;
// returns whether its optional columns are there (all of them).
bool CheckColumns(const TableSpec& spec, const std::set<std::string>& columns,
                  std::vector<std::string>* misfits) {
  std::vector<std::string> missing, unknown, optional_found;
  for (const std::string& c : spec.columns) {
    if (!columns.count(c)) missing.push_back(c);
  }
  for (const std::string& c : columns) {
    const bool known =
        std::count(spec.columns.begin(), spec.columns.end(), c) ||
        std::count(spec.optional_columns.begin(), spec.optional_columns.end(),
                   c);
    if (!known) unknown.push_back(c);
    if (std::count(spec.optional_columns.begin(), spec.optional_columns.end(),
                   c)) {
      optional_found.push_back(c);
    }
  }
  if (!missing.empty()) {
    misfits->push_back(
        fmt::format("{} lacks column(s) {}", spec.name, Join(missing, ", ")));
  }
  if (!unknown.empty()) {
    misfits->push_back(
        fmt::format("{} has column(s) {} that no COLMAP "
                    "schema obsfm knows has",
                    spec.name, Join(unknown, ", ")));
  }
  if (!optional_found.empty() &&
      optional_found.size() != spec.optional_columns.size()) {
    misfits->push_back(fmt::format("{} has {} of its columns {}", spec.name,
                                   Join(optional_found, ", "),
                                   Join(spec.optional_columns, ", ")));
  }
  return !optional_found.empty() &&
         optional_found.size() == spec.optional_columns.size();
}

}  // namespace

const char* DatabaseSchemaName(DatabaseSchema schema) {
  return schema == DatabaseSchema::kColmap4 ? "4" : "3.8";
}

std::optional<DatabaseSchema> DatabaseSchemaFromName(const std::string& name) {
  if (name == "3.8") return DatabaseSchema::kColmap38;
  if (name == "4") return DatabaseSchema::kColmap4;
  return std::nullopt;
}

DatabaseLayout LayoutOf(DatabaseSchema schema) {
  DatabaseLayout layout;
  layout.schema = schema;
  const bool four = schema == DatabaseSchema::kColmap4;
  layout.image_prior_columns = !four;
  layout.rigs_and_frames = four;
  layout.typed_descriptors = four;
  return layout;
}

const char* SchemaSql(DatabaseSchema schema) {
  return schema == DatabaseSchema::kColmap4 ? kSchema4 : kSchema38;
}

std::optional<DatabaseLayout> ReadDatabaseLayout(sqlite3* db,
                                                 const std::string& path) {
  const std::set<std::string> tables = TableNames(db, path);
  auto present = [&](const std::vector<TableSpec>& specs) {
    size_t n = 0;
    for (const TableSpec& t : specs) n += tables.count(t.name);
    return n;
  };
  const size_t core = present(CoreTables()), rig = present(RigTables());
  if (core == 0 && rig == 0) return std::nullopt;
  std::vector<std::string> misfits;
  DatabaseLayout layout;
  for (const TableSpec& spec : CoreTables()) {
    if (!tables.count(spec.name)) {
      misfits.push_back(fmt::format("no table {}", spec.name));
      continue;
    }
    const bool optional =
        CheckColumns(spec, ColumnNames(db, path, spec.name), &misfits);
    if (spec.name == std::string("images"))
      layout.image_prior_columns = optional;
    if (spec.name == std::string("descriptors"))
      layout.typed_descriptors = optional;
  }
  if (rig > 0 && rig < RigTables().size()) {
    std::vector<std::string> missing;
    for (const TableSpec& t : RigTables()) {
      if (!tables.count(t.name)) missing.push_back(t.name);
    }
    misfits.push_back(fmt::format(
        "no table(s) {} (COLMAP 4 has rigs, rig_sensors, frames, frame_data "
        "and pose_priors together)",
        Join(missing, ", ")));
  }
  for (const TableSpec& spec : RigTables()) {
    if (tables.count(spec.name))
      CheckColumns(spec, ColumnNames(db, path, spec.name), &misfits);
  }
  layout.rigs_and_frames = rig == RigTables().size();
  layout.schema = layout.image_prior_columns ? DatabaseSchema::kColmap38
                                             : DatabaseSchema::kColmap4;
  if (layout.schema == DatabaseSchema::kColmap4 && misfits.empty()) {
    if (!layout.rigs_and_frames) {
      misfits.push_back(
          "images has no prior columns (COLMAP 4's) but there are no rigs, "
          "rig_sensors, frames, frame_data and pose_priors tables");
    }
    if (!layout.typed_descriptors)
      misfits.push_back("descriptors has no type column (COLMAP 4's has)");
  }
  if (!misfits.empty()) {
    throw InputError(
        path, 0,
        "is a database of neither COLMAP 3.8's schema nor 4.x's, which obsfm "
        "reads and writes: " +
            Join(misfits, "; ") + " (nothing was written to it)");
  }
  return layout;
}

std::string DescriptorTypeName(int type) {
  static const std::map<int, const char*> names = {
      {-1, "UNDEFINED"}, {0, "SIFT"},   {1, "ALIKED_N16ROT"},
      {2, "ALIKED_N32"}, {3, "LOMA_B"}, {4, "LOMA_B128"}};
  const auto it = names.find(type);
  return it != names.end() ? it->second : fmt::format("type {}", type);
}

}  // namespace obsfm
