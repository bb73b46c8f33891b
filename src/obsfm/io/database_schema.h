#pragma once

#include <optional>
#include <string>

struct sqlite3;

namespace obsfm {

// The COLMAP database schemas obsfm reads and writes. 3.8's images carry
// their prior pose in columns (prior_qw .. prior_tz); 4.x moved the priors to
// a pose_priors table, grouped images into frames of sensor rigs (rigs,
// rig_sensors, frames, frame_data) and typed the descriptors.
enum class DatabaseSchema { kColmap38, kColmap4 };

// "3.8" and "4", as --database-schema takes them.
const char* DatabaseSchemaName(DatabaseSchema schema);
std::optional<DatabaseSchema> DatabaseSchemaFromName(const std::string& name);

// What a database holds, found from its tables and columns (not from a
// version number, which COLMAP does not write).
struct DatabaseLayout {
  // kColmap4 when the images have no prior columns (COLMAP 4 wrote it);
  // a 3.8 database that COLMAP 4 opened keeps its columns, gains 4.x's
  // tables (empty) and a descriptor type, and reads as kColmap38 with
  // rigs_and_frames and typed_descriptors set.
  DatabaseSchema schema = DatabaseSchema::kColmap38;
  bool image_prior_columns = true;  // images.prior_qw .. prior_tz
  // rigs, rig_sensors, frames, frame_data and pose_priors.
  bool rigs_and_frames = false;
  bool typed_descriptors = false;  // descriptors.type
};

// The layout of an open database; nullopt when it holds no COLMAP table
// (a new file). A database whose COLMAP tables fit neither schema (another
// program's, or a newer COLMAP's) is an InputError naming `path` and every
// table and column that did not fit; nothing is written to it.
std::optional<DatabaseLayout> ReadDatabaseLayout(sqlite3* db,
                                                 const std::string& path);

// The layout a new database of `schema` gets, and the SQL that creates its
// tables exactly as COLMAP's `database_creator` of that version does.
DatabaseLayout LayoutOf(DatabaseSchema schema);
const char* SchemaSql(DatabaseSchema schema);

// COLMAP 4's codes: sensor types, pose prior coordinate systems and
// descriptor types (FeatureExtractorType).
inline constexpr int kSensorTypeCamera = 0;
inline constexpr int kCoordinateSystemUndefined = -1;
inline constexpr int kCoordinateSystemWgs84 = 0;
inline constexpr int kCoordinateSystemCartesian = 1;
inline constexpr int kDescriptorTypeSift = 0;
// A descriptor type's name ("SIFT", "ALIKED_N32"; "type 7" when unknown).
std::string DescriptorTypeName(int type);

}  // namespace obsfm
