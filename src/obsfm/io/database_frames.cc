// COLMAP 4's tables of a Database: pose priors, rigs and frames.
#include <fmt/format.h>
#include <sqlite3.h>

#include <array>
#include <cmath>
#include <map>
#include <sstream>

#include "obsfm/io/database.h"
#include "obsfm/io/sqlite_statement.h"
#include "obsfm/scene/rigid_transform.h"
#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"

namespace obsfm {
namespace {

using sqlite::Statement;

// A fixed-size blob of doubles; NULL or empty: none (NaN). Another size is
// the file's fault, named by `what`.
template <int N>
Eigen::Matrix<double, N, 1> DoublesOf(const Statement& s, int col,
                                      const std::string& path,
                                      const std::string& what) {
  Eigen::Matrix<double, N, 1> v =
      Eigen::Matrix<double, N, 1>::Constant(std::nan(""));
  if (s.IsNull(col) || s.Bytes(col) == 0) return v;
  if (s.Bytes(col) != N * sizeof(double)) {
    throw InputError(path, 0,
                     fmt::format("{}: a blob of {} bytes, not {} doubles", what,
                                 s.Bytes(col), N));
  }
  s.Blob(col, v.data(), N);
  return v;
}

PriorPositionFrame FrameOfCoordinateSystem(int64_t code) {
  if (code == kCoordinateSystemWgs84) return PriorPositionFrame::kWgs84;
  if (code == kCoordinateSystemCartesian) return PriorPositionFrame::kCartesian;
  return PriorPositionFrame::kUnconvertible;
}

// sensor_from_rig as COLMAP 4 stores it: qw qx qy qz tx ty tz, doubles.
void BindRigid(Statement& s, int i, const Rigid3d& t) {
  const std::array<double, 7> v = PoseNumbers(t);
  s.BindBlob(i, v.data(), sizeof(v));
}

// " AND column = id" when reading one image's rows, else nothing.
std::string OnlyImage(const std::vector<DbImage>& images, const char* column) {
  return images.size() == 1
             ? fmt::format(" AND {} = {}", column, images.front().image_id)
             : "";
}

}  // namespace

void Database::ReadPriorsAndFrames(std::vector<DbImage>* images) const {
  std::map<int64_t, DbImage*> by_id;
  for (DbImage& image : *images) by_id[image.image_id] = &image;
  ReadPosePriors(by_id, OnlyImage(*images, "corr_data_id"));
  if (!layout_.image_prior_columns) ReadPriorRotations(images);
  Statement f(db_,
              Prepare("SELECT frame_id, data_id FROM frame_data WHERE "
                      "sensor_type = 0" +
                      OnlyImage(*images, "data_id") + ";"),
              path_);
  while (f.Step()) {
    const auto it = by_id.find(f.Int(1));
    if (it != by_id.end()) it->second->frame_id = f.Int(0);
  }
}

void Database::ReadPosePriors(const std::map<int64_t, DbImage*>& by_id,
                              const std::string& only) const {
  Statement s(db_,
              Prepare("SELECT corr_data_id, position, position_covariance, "
                      "gravity, coordinate_system FROM pose_priors WHERE "
                      "corr_sensor_type = 0" +
                      only + " ORDER BY pose_prior_id;"),
              path_);
  while (s.Step()) {
    const auto it = by_id.find(s.Int(0));
    if (it == by_id.end()) continue;
    DbImage& image = *it->second;
    const std::string what =
        fmt::format("pose_priors of image \"{}\"", EchoText(image.name, 200));
    const Eigen::Vector3d position = DoublesOf<3>(s, 1, path_, what);
    image.prior_covariance = Eigen::Map<const Eigen::Matrix3d>(
        DoublesOf<9>(s, 2, path_, what).data());
    image.prior_gravity = DoublesOf<3>(s, 3, path_, what);
    // 3.8's columns, where a database has both, are what obsfm wrote.
    if (image.prior_t.allFinite() || !position.allFinite()) continue;
    image.prior_t = position;
    image.prior_coordinate_system = static_cast<int>(s.Int(4));
    image.prior_frame = FrameOfCoordinateSystem(s.Int(4));
  }
}

// One image's by its key, all at once for many.
void Database::ReadPriorRotations(std::vector<DbImage>* images) const {
  const bool one = images->size() == 1;
  const std::map<std::string, std::string> all =
      one ? std::map<std::string, std::string>{}
          : ReadValues(kPriorRotationsTable);
  for (DbImage& image : *images) {
    const std::string key = std::to_string(image.image_id);
    std::optional<std::string> text;
    if (one) {
      text = ReadValue(kPriorRotationsTable, key);
    } else if (const auto it = all.find(key); it != all.end()) {
      text = it->second;
    }
    if (!text) continue;
    std::istringstream in(*text);
    Eigen::Vector4d q;
    if (!(in >> q[0] >> q[1] >> q[2] >> q[3]) || !q.allFinite()) {
      throw InputError(
          path_, 0,
          fmt::format("{}: image {} has rotation \"{}\", not four numbers",
                      kPriorRotationsTable.name, key, EchoText(*text, 80)));
    }
    image.prior_q = q;
  }
}

// The position as its coordinate system says (obsfm's metres: CARTESIAN),
// the covariance, and gravity from the rotation: the world's down (-z of
// ENU) in the camera frame, as COLMAP 4 keeps it.
void Database::WritePosePrior(const DbImage& image, int64_t image_id) {
  Statement s(db_,
              Prepare("INSERT OR REPLACE INTO pose_priors(corr_data_id, "
                      "corr_sensor_id, corr_sensor_type, position, "
                      "position_covariance, gravity, coordinate_system) "
                      "VALUES(?, ?, 0, ?, ?, ?, ?);"),
              path_);
  s.Bind(1, image_id);
  s.Bind(2, image.camera_id);
  s.BindBlob(3, image.prior_t.data(), 3 * sizeof(double));
  s.BindBlob(4, image.prior_covariance.data(), 9 * sizeof(double));
  Eigen::Vector3d gravity = image.prior_gravity;
  if (image.prior_q.allFinite()) {
    const Eigen::Quaterniond q(image.prior_q[0], image.prior_q[1],
                               image.prior_q[2], image.prior_q[3]);
    gravity = q.normalized() * Eigen::Vector3d(0, 0, -1);
  }
  s.BindBlob(5, gravity.data(), 3 * sizeof(double));
  s.Bind(6, static_cast<int64_t>(image.prior_frame == PriorPositionFrame::kWgs84
                                     ? kCoordinateSystemWgs84
                                     : kCoordinateSystemCartesian));
  s.Step();
}

int64_t Database::WriteRig(const DbRig& rig) {
  Statement s(db_,
              Prepare("INSERT INTO rigs(rig_id, ref_sensor_id, "
                      "ref_sensor_type) VALUES(?, ?, 0);"),
              path_);
  if (rig.rig_id >= 0) s.Bind(1, rig.rig_id);
  s.Bind(2, rig.ref_camera_id);
  s.Step();
  const int64_t id = sqlite3_last_insert_rowid(db_);
  for (const auto& [camera_id, sensor_from_rig] : rig.cameras) {
    Statement c(db_,
                Prepare("INSERT INTO rig_sensors(rig_id, sensor_id, "
                        "sensor_type, sensor_from_rig) VALUES(?, ?, 0, ?);"),
                path_);
    c.Bind(1, id);
    c.Bind(2, camera_id);
    if (sensor_from_rig) BindRigid(c, 3, *sensor_from_rig);
    c.Step();
  }
  return id;
}

std::vector<DbRig> Database::ReadRigs() const {
  std::vector<DbRig> rigs;
  if (!layout_.rigs_and_frames) return rigs;
  std::map<int64_t, size_t> index;
  Statement s(db_,
              Prepare("SELECT rig_id, ref_sensor_id FROM rigs WHERE "
                      "ref_sensor_type = 0 ORDER BY rig_id;"),
              path_);
  while (s.Step()) {
    index[s.Int(0)] = rigs.size();
    rigs.push_back({s.Int(0), s.Int(1), {}});
  }
  Statement c(db_,
              Prepare("SELECT rig_id, sensor_id, sensor_from_rig FROM "
                      "rig_sensors WHERE sensor_type = 0 ORDER BY rig_id, "
                      "sensor_id;"),
              path_);
  while (c.Step()) {
    const auto it = index.find(c.Int(0));
    if (it == index.end()) continue;
    const Eigen::Matrix<double, 7, 1> v = DoublesOf<7>(
        c, 2, path_, fmt::format("sensor_from_rig of camera {}", c.Int(1)));
    std::optional<Rigid3d> pose;
    if (v.allFinite()) pose = PoseFromNumbers(v.data());
    rigs[it->second].cameras.emplace_back(c.Int(1), pose);
  }
  return rigs;
}

std::optional<int64_t> Database::RigOfCamera(int64_t camera_id) const {
  if (!layout_.rigs_and_frames) return std::nullopt;
  Statement s(db_,
              Prepare("SELECT rig_id FROM rigs WHERE ref_sensor_id = ? AND "
                      "ref_sensor_type = 0 UNION SELECT rig_id FROM "
                      "rig_sensors WHERE sensor_id = ? AND sensor_type = 0;"),
              path_);
  s.Bind(1, camera_id);
  s.Bind(2, camera_id);
  if (!s.Step()) return std::nullopt;
  return s.Int(0);
}

int64_t Database::WriteFrame(const DbFrame& frame) {
  Statement s(db_,
              Prepare("INSERT INTO frames(frame_id, rig_id) VALUES(?, ?);"),
              path_);
  if (frame.frame_id >= 0) s.Bind(1, frame.frame_id);
  s.Bind(2, frame.rig_id);
  s.Step();
  const int64_t id = sqlite3_last_insert_rowid(db_);
  for (const int64_t image_id : frame.image_ids) {
    Statement d(db_,
                Prepare("INSERT INTO frame_data(frame_id, data_id, sensor_id, "
                        "sensor_type) SELECT ?, image_id, camera_id, 0 FROM "
                        "images WHERE image_id = ?;"),
                path_);
    d.Bind(1, id);
    d.Bind(2, image_id);
    d.Step();
    if (sqlite3_changes(db_) != 1) {
      throw std::runtime_error(
          fmt::format("{}: no image {} for frame {}", path_, image_id, id));
    }
  }
  return id;
}

std::vector<DbFrame> Database::ReadFrames() const {
  std::vector<DbFrame> frames;
  if (!layout_.rigs_and_frames) return frames;
  std::map<int64_t, size_t> index;
  Statement s(db_,
              Prepare("SELECT frame_id, rig_id FROM frames ORDER BY "
                      "frame_id;"),
              path_);
  while (s.Step()) {
    index[s.Int(0)] = frames.size();
    frames.push_back({s.Int(0), s.Int(1), {}});
  }
  Statement d(db_,
              Prepare("SELECT frame_id, data_id FROM frame_data WHERE "
                      "sensor_type = 0 ORDER BY frame_id, data_id;"),
              path_);
  while (d.Step()) {
    const auto it = index.find(d.Int(0));
    if (it != index.end()) frames[it->second].image_ids.push_back(d.Int(1));
  }
  return frames;
}

}  // namespace obsfm
