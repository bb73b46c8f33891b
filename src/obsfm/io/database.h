#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "obsfm/geometry/camera_model.h"
#include "obsfm/io/database_schema.h"
#include "obsfm/scene/colmap_camera.h"
#include "obsfm/scene/features.h"
#include "obsfm/scene/reconstruction.h"
#include "obsfm/scene/two_view_geometry.h"

struct sqlite3;
struct sqlite3_stmt;

namespace obsfm {

struct DbCamera {
  int64_t camera_id = -1;
  int model = static_cast<int>(CameraModelId::kFullOpenCv);
  int width = 0, height = 0;
  std::vector<double> params;
  bool prior_focal_length = false;
};

// How an image's prior position reads.
enum class PriorPositionFrame {
  // COLMAP 3.8's prior columns, which say nothing of their frame: obsfm's
  // local ENU metres where the database says so (kPriorPositionsKey), else
  // COLMAP's GPS latitude, longitude and altitude (ReadPriorPositions).
  kUnstated,
  kWgs84,      // 4.x: latitude, longitude (degrees), ellipsoidal height
  kCartesian,  // 4.x: metres in a frame of the writer's
  // 4.x: a coordinate system obsfm cannot convert (prior_coordinate_system
  // holds its code); the image is mapped without it.
  kUnconvertible,
};

struct DbImage {
  int64_t image_id = -1;
  std::string name;
  int64_t camera_id = -1;
  // The prior rotation (cam_from_world quaternion w, x, y, z) and position
  // (the camera centre, as prior_frame says; obsfm's are in the local ENU
  // frame, metres). NaN: none. 3.8 keeps both in the image's prior columns;
  // 4.x the position in pose_priors and the rotation only as its gravity
  // (obsfm keeps the rotation in a table of its own).
  Eigen::Vector4d prior_q = Eigen::Vector4d::Constant(std::nan(""));
  Eigen::Vector3d prior_t = Eigen::Vector3d::Constant(std::nan(""));
  PriorPositionFrame prior_frame = PriorPositionFrame::kUnstated;
  int prior_coordinate_system = -1;  // 4.x's code, as stored
  // 4.x: the position's covariance (m^2; NaN: none) and gravity's direction
  // in the camera frame (NaN: none).
  Eigen::Matrix3d prior_covariance = Eigen::Matrix3d::Constant(std::nan(""));
  Eigen::Vector3d prior_gravity = Eigen::Vector3d::Constant(std::nan(""));
  int64_t frame_id = -1;  // 4.x: the frame (exposure) holding the image
};

// A COLMAP 4 sensor rig of cameras: the reference camera defines the rig
// frame; each other camera's sensor_from_rig (nullopt: unknown).
struct DbRig {
  int64_t rig_id = -1;
  int64_t ref_camera_id = -1;
  std::vector<std::pair<int64_t, std::optional<Rigid3d>>> cameras;
};

// A COLMAP 4 frame: the images one rig took at one time.
struct DbFrame {
  int64_t frame_id = -1;
  int64_t rig_id = -1;
  std::vector<int64_t> image_ids;
};

// What the images' prior_tx/ty/tz hold. obsfm writes camera centres in its
// local ENU frame (metres) and says so under this key; COLMAP 3.8 writes
// the EXIF GPS latitude, longitude (degrees) and altitude, and no rotation.
inline constexpr const char* kPriorPositionsKey = "prior_positions";
inline constexpr const char* kPriorPositionsLocalEnu = "local_enu_m";

// The SQLite database of a workspace, in COLMAP 3.8's schema or 4.x's
// exactly (database_schema.h), so that COLMAP reads what obsfm writes and
// vice versa. A database is read and continued in the schema it has;
// obsfm's own tables (obsfm_*) are added only when it first writes one of
// its notes, so a database it refuses stays as it was. Move-only; every
// call throws std::runtime_error naming the database on a SQLite error.
class Database {
 public:
  // Opens, creating the file and, for a new one, the tables of `schema`
  // (default 3.8). An existing database keeps its own schema: `schema`
  // given and different is an InputError, as is a database of neither.
  static Database Open(const std::string& path,
                       std::optional<DatabaseSchema> schema = std::nullopt);
  // A database that must exist with COLMAP's tables (match, map): a
  // missing, empty (0 bytes) or foreign SQLite file is an InputError, and
  // nothing is written to it.
  static Database OpenExisting(const std::string& path);

  const DatabaseLayout& layout() const { return layout_; }
  DatabaseSchema schema() const { return layout_.schema; }
  // Whether new images belong in frames of rigs: a 4.x database, or a 3.8
  // one COLMAP 4 opened whose images are in frames already.
  bool UsesFrames() const;

  // obsfm's notes in its own table beside COLMAP's (nullopt: none).
  std::optional<std::string> ReadInfo(const std::string& key) const;
  void WriteInfo(const std::string& key, const std::string& value);

  // The fingerprint of the file an image's features were extracted from
  // (ImageFileFingerprint), so that another file under the same name is
  // told apart; "" when none is recorded (a COLMAP or older database).
  std::string ReadImageFingerprint(const std::string& name) const;
  void WriteImageFingerprint(const std::string& name,
                             const std::string& fingerprint);
  // What produced each image's features ("cpu", "vulkan", "opencl"; "cpu
  // fallback" when a GPU backend left the image to the CPU path), written
  // with them: a resumed run reports the whole block's, by image name.
  std::map<std::string, std::string> ReadImageBackends() const;
  void WriteImageBackend(const std::string& name, const std::string& backend);
  // Why extraction skipped an image it could not use (a file that is not a
  // readable image, a size its camera does not have), by image name: its
  // pairs are left out of matching with the reason, not stored as done.
  // Cleared when the image's features are written.
  std::map<std::string, std::string> ReadSkippedImages() const;
  // A rolling-shutter camera's frame readout time (seconds) and where it
  // came from ("rig", "xmp", "table"), by camera id: what the mapper models.
  struct CameraReadout {
    double readout_s = 0;
    std::string source;
  };
  std::map<int64_t, CameraReadout> ReadCameraReadouts() const;
  void WriteCameraReadout(int64_t camera_id, const CameraReadout& readout);
  void WriteSkippedImage(const std::string& name, const std::string& why);
  void ClearSkippedImage(const std::string& name);
  Database(Database&& other) noexcept;
  Database& operator=(Database&& other) noexcept;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  ~Database();

  const std::string& path() const { return path_; }

  // COLMAP's pair id: image_id1 * 2147483647 + image_id2 with id1 < id2.
  static uint64_t PairId(int64_t image_id1, int64_t image_id2);
  static std::pair<int64_t, int64_t> ImagePair(uint64_t pair_id);

  int64_t WriteCamera(const DbCamera& camera);  // returns the new id
  // Rewrites the camera with camera.camera_id (COLMAP's UpdateCamera);
  // throws when there is none.
  void UpdateCamera(const DbCamera& camera);
  std::vector<DbCamera> ReadCameras() const;

  // Returns the new id. The priors go where the schema keeps them (3.8's
  // columns; 4.x's pose_priors, with gravity from the rotation, and the
  // rotation in obsfm's table); a 3.8 database COLMAP 4 opened gets both.
  int64_t WriteImage(const DbImage& image);
  std::optional<DbImage> ReadImage(const std::string& name) const;
  std::vector<DbImage> ReadImages() const;

  // COLMAP 4's rigs and frames (none in a 3.8 database). A camera is in at
  // most one rig.
  int64_t WriteRig(const DbRig& rig);  // returns the new id
  std::vector<DbRig> ReadRigs() const;
  std::optional<int64_t> RigOfCamera(int64_t camera_id) const;
  int64_t WriteFrame(const DbFrame& frame);  // returns the new id
  std::vector<DbFrame> ReadFrames() const;

  bool HasKeypoints(int64_t image_id) const;
  bool HasDescriptors(int64_t image_id) const;
  void WriteKeypoints(int64_t image_id, const FeatureKeypoints& keypoints);
  void WriteDescriptors(int64_t image_id,
                        const FeatureDescriptors& descriptors);
  FeatureKeypoints ReadKeypoints(int64_t image_id) const;
  FeatureDescriptors ReadDescriptors(int64_t image_id) const;

  // Matches are given for (image_id1, image_id2) in either order; they are
  // stored for the ordered pair, with columns swapped when needed.
  bool HasMatches(int64_t image_id1, int64_t image_id2) const;
  void WriteMatches(int64_t image_id1, int64_t image_id2,
                    const FeatureMatches& matches);
  FeatureMatches ReadMatches(int64_t image_id1, int64_t image_id2) const;

  bool HasTwoViewGeometry(int64_t image_id1, int64_t image_id2) const;
  void WriteTwoViewGeometry(int64_t image_id1, int64_t image_id2,
                            const TwoViewGeometry& geometry);
  TwoViewGeometry ReadTwoViewGeometry(int64_t image_id1,
                                      int64_t image_id2) const;

  // Every stored two-view geometry's pair (id1 < id2), config and inlier
  // matches (the matrices are left out), in pair id order; a config code
  // COLMAP 3.8 does not have reads as kUndefined.
  std::vector<VerifiedPair> ReadVerifiedPairs() const;

  size_t NumRows(const std::string& table) const;
  bool HasRows(const std::string& table) const;

  // Removes the matches and two-view geometries of every pair not in
  // `keep` (pair ids); returns how many pairs were removed.
  size_t DeletePairsNotIn(const std::set<uint64_t>& keep);
  // Removes all matches and two-view geometries (features stay).
  void DeleteAllMatches();

  // Everything between Begin and Commit is one SQLite transaction: a crash
  // leaves the database as it was at the last commit.
  void BeginTransaction();
  void Commit();
  void Rollback();

 private:
  struct KeyValueTable {
    const char* name;
    const char* key;
    const char* value;
  };
  static const KeyValueTable kInfoTable, kImageFilesTable, kImageBackendsTable,
      kSkippedImagesTable, kCameraReadoutsTable, kPriorRotationsTable;
  static const std::array<const KeyValueTable*, 6> kOwnTables;
  std::map<std::string, std::string> ReadValues(
      const KeyValueTable& table) const;
  std::optional<std::string> ReadValue(const KeyValueTable& table,
                                       const std::string& key) const;
  void WriteValue(const KeyValueTable& table, const std::string& key,
                  const std::string& value);
  void EraseValue(const KeyValueTable& table, const std::string& key);

  Database() = default;
  // obsfm's tables, created before its first note is written.
  void EnsureOwnTables();
  bool HasTable(const std::string& table) const;
  // 4.x: the pose priors, obsfm's prior rotations and the frames of
  // `images`.
  void ReadPriorsAndFrames(std::vector<DbImage>* images) const;
  // `only`: an SQL condition on corr_data_id, or "" for every row.
  void ReadPosePriors(const std::map<int64_t, DbImage*>& by_id,
                      const std::string& only) const;
  void ReadPriorRotations(std::vector<DbImage>* images) const;
  void WritePosePrior(const DbImage& image, int64_t image_id);
  void Execute(const std::string& sql) const;
  sqlite3_stmt* Prepare(const std::string& sql) const;
  void Close();

  sqlite3* db_ = nullptr;
  std::string path_;
  DatabaseLayout layout_;
  bool own_tables_ = false;  // every one of kOwnTables exists
};

// The intrinsics of a database camera (IntrinsicsFromColmap); a camera
// model or parameters obsfm cannot hold are an InputError naming the
// database and the camera.
CameraIntrinsics IntrinsicsOf(const DbCamera& camera,
                              const std::string& database_path);

// RAII transaction: commits in Commit(), rolls back when destroyed without.
class DatabaseTransaction {
 public:
  explicit DatabaseTransaction(Database& database);
  ~DatabaseTransaction();
  void Commit();
  DatabaseTransaction(const DatabaseTransaction&) = delete;
  DatabaseTransaction& operator=(const DatabaseTransaction&) = delete;

 private:
  Database& database_;
  bool done_ = false;
};

}  // namespace obsfm
