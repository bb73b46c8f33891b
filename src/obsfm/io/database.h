#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "obsfm/geometry/camera_model.h"
#include "obsfm/scene/colmap_camera.h"
#include "obsfm/scene/features.h"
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

struct DbImage {
  int64_t image_id = -1;
  std::string name;
  int64_t camera_id = -1;
  // COLMAP 3.8's prior columns: rotation (cam_from_world quaternion w, x, y,
  // z) and, as COLMAP's spatial matcher reads them, the position prior (here
  // the camera centre in the local ENU frame, metres). NaN: none.
  Eigen::Vector4d prior_q = Eigen::Vector4d::Constant(std::nan(""));
  Eigen::Vector3d prior_t = Eigen::Vector3d::Constant(std::nan(""));
};

// What the images' prior_tx/ty/tz hold. obsfm writes camera centres in its
// local ENU frame (metres) and says so under this key; COLMAP 3.8 writes
// the EXIF GPS latitude, longitude (degrees) and altitude, and no rotation.
inline constexpr const char* kPriorPositionsKey = "prior_positions";
inline constexpr const char* kPriorPositionsLocalEnu = "local_enu_m";

// The SQLite database of a workspace, with COLMAP 3.8's schema exactly, so
// that `colmap mapper` and friends read what obsfm writes and vice versa.
// Move-only; every call throws std::runtime_error naming the database on a
// SQLite error.
class Database {
 public:
  // Opens (creating the file and the tables when missing). A database with
  // no images is marked as obsfm's (kPriorPositionsKey).
  static Database Open(const std::string& path);
  // A database that must exist with COLMAP's tables (match, map): a
  // missing, empty (0 bytes) or foreign SQLite file is an InputError, and
  // nothing is written to it.
  static Database OpenExisting(const std::string& path);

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

  int64_t WriteImage(const DbImage& image);  // returns the new id
  std::optional<DbImage> ReadImage(const std::string& name) const;
  std::vector<DbImage> ReadImages() const;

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
      kSkippedImagesTable, kCameraReadoutsTable;
  std::map<std::string, std::string> ReadValues(
      const KeyValueTable& table) const;
  std::optional<std::string> ReadValue(const KeyValueTable& table,
                                       const std::string& key) const;
  void WriteValue(const KeyValueTable& table, const std::string& key,
                  const std::string& value);
  void EraseValue(const KeyValueTable& table, const std::string& key);

  Database() = default;
  void Execute(const std::string& sql) const;
  sqlite3_stmt* Prepare(const std::string& sql) const;
  void Close();

  sqlite3* db_ = nullptr;
  std::string path_;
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
