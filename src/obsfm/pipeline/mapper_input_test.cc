#include "obsfm/pipeline/mapper_input.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>

#include "obsfm/geometry/geodetic.h"
#include "obsfm/testing/test_dir.h"

namespace obsfm {
namespace {

// Two images with prior positions `a` and `b` (and prior rotations when
// `rotation`) in a database; `colmap`: without obsfm's mark, as COLMAP 3.8
// writes one.
std::string MakeDatabase(const std::filesystem::path& path,
                         const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         bool rotation, bool colmap) {
  {
    Database db = Database::Open(path.string());
    DbCamera camera;
    camera.width = 1200;
    camera.height = 900;
    camera.params = {1000, 600, 450, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    const int64_t camera_id = db.WriteCamera(camera);
    int k = 0;
    for (const Eigen::Vector3d& t : {a, b}) {
      DbImage image;
      image.name = "img" + std::to_string(k++) + ".jpg";
      image.camera_id = camera_id;
      image.prior_t = t;
      if (rotation) image.prior_q = Eigen::Vector4d(1, 0, 0, 0);
      db.WriteImage(image);
    }
  }
  if (colmap) {
    sqlite3* raw = nullptr;
    EXPECT_EQ(sqlite3_open(path.string().c_str(), &raw), SQLITE_OK);
    EXPECT_EQ(
        sqlite3_exec(raw, "DROP TABLE obsfm_info;", nullptr, nullptr, nullptr),
        SQLITE_OK);
    sqlite3_close(raw);
  }
  return path.string();
}

const Eigen::Vector3d kGpsA(46.8426, -71.2040, 120.0);
const Eigen::Vector3d kGpsB(46.8430, -71.2030, 122.0);

TEST(ReadPriorPositions, ColmapGpsDegreesBecomeLocalEnuMetres) {
  ScopedTestDir dir;
  const Database db = Database::Open(
      MakeDatabase(dir.path() / "colmap.db", kGpsA, kGpsB, false, true));
  std::optional<Eigen::Vector2d> origin;
  const std::vector<DbImage> images = ReadPriorPositions(db, &origin);
  ASSERT_TRUE(origin);
  EXPECT_NEAR(origin->x(), 46.8428, 1e-9);
  EXPECT_NEAR(origin->y(), -71.2035, 1e-9);
  // Independent of the frame's implementation: 0.0004 deg of latitude is
  // 44.5 m, 0.001 deg of longitude at 46.84 deg is 76.3 m.
  const Eigen::Vector3d d = images[1].prior_t - images[0].prior_t;
  EXPECT_NEAR(d.x(), 76.3, 0.3);
  EXPECT_NEAR(d.y(), 44.5, 0.3);
  EXPECT_NEAR(d.z(), 2.0, 0.01);
  EXPECT_LT(images[0].prior_t.head<2>().norm(), 60.0);
}

TEST(ReadPriorPositions, ObsfmMetresStayAsTheyAre) {
  ScopedTestDir dir;
  // Metres that look like degrees: obsfm's mark says what they are.
  const Eigen::Vector3d a(12, 40, 100), b(30, -20, 100);
  for (const bool marked : {true, false}) {
    const Database db =
        Database::Open(MakeDatabase(dir.path() / (marked ? "m.db" : "u.db"), a,
                                    b, /*rotation=*/!marked, !marked));
    std::optional<Eigen::Vector2d> origin;
    const std::vector<DbImage> images = ReadPriorPositions(db, &origin);
    EXPECT_FALSE(origin) << marked;
    EXPECT_EQ(images[0].prior_t, a);
    EXPECT_EQ(images[1].prior_t, b);
  }
  // Unmarked, no rotation, but no latitude either: metres.
  const Database db = Database::Open(MakeDatabase(
      dir.path() / "far.db", Eigen::Vector3d(500, 12, 3), b, false, true));
  std::optional<Eigen::Vector2d> origin;
  EXPECT_EQ(ReadPriorPositions(db, &origin)[0].prior_t.x(), 500);
  EXPECT_FALSE(origin);
}

// A COLMAP 4 database: WGS84 priors converted around the origin given (the
// priors stage's) or their mean; CARTESIAN metres kept; a coordinate system
// obsfm cannot convert dropped, the image mapped without it; covariances
// give sigmas, frames of several images exposures.
TEST(ReadPriorPositions, Colmap4PosePriorsByTheirCoordinateSystem) {
  ScopedTestDir dir;
  const std::string path = (dir.path() / "c4.db").string();
  {
    Database db = Database::Open(path, DatabaseSchema::kColmap4);
    DbCamera camera;
    camera.width = 1200;
    camera.height = 900;
    camera.params = {1000, 600, 450, 0};
    camera.model = static_cast<int>(CameraModelId::kSimpleRadial);
    const int64_t camera_id = db.WriteCamera(camera);
    const int64_t rig = db.WriteRig({-1, camera_id, {}});
    std::vector<int64_t> ids;
    for (int k = 0; k < 4; ++k) {
      DbImage image;
      image.name = "img" + std::to_string(k) + ".jpg";
      image.camera_id = camera_id;
      image.prior_t =
          k < 2 ? (k == 0 ? kGpsA : kGpsB) : Eigen::Vector3d(10.0 * k, 5, 100);
      image.prior_frame =
          k < 2 ? PriorPositionFrame::kWgs84 : PriorPositionFrame::kCartesian;
      if (k == 0)
        image.prior_covariance = Eigen::Vector3d(4, 4, 9).asDiagonal();
      ids.push_back(db.WriteImage(image));
    }
    db.WriteFrame({-1, rig, {ids[0], ids[1]}});
    db.WriteFrame({-1, rig, {ids[2]}});
  }
  {
    // What a writer obsfm cannot read put in: image 3's prior is
    // UNDEFINED.
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &raw), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(raw,
                           "UPDATE pose_priors SET coordinate_system = -1 "
                           "WHERE corr_data_id = 4;",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(raw);
  }
  const Database db = Database::OpenExisting(path);
  std::optional<Eigen::Vector2d> mean;
  std::vector<DbImage> images = ReadPriorPositions(db, &mean);
  ASSERT_EQ(images.size(), 4u);
  ASSERT_TRUE(mean);
  EXPECT_NEAR(mean->x(), 46.8428, 1e-9);
  const Eigen::Vector3d d = images[1].prior_t - images[0].prior_t;
  EXPECT_NEAR(d.x(), 76.3, 0.3);
  EXPECT_NEAR(d.y(), 44.5, 0.3);
  EXPECT_EQ(images[2].prior_t, Eigen::Vector3d(20, 5, 100));
  EXPECT_FALSE(images[3].prior_t.allFinite());
  // Around the priors stage's origin, the first image is at its ENU place.
  const Eigen::Vector2d at(kGpsA.x(), kGpsA.y());
  images = ReadPriorPositions(db, &mean, at);
  EXPECT_FALSE(mean);
  EXPECT_NEAR(images[0].prior_t.head<2>().norm(), 0, 1e-6);
  EXPECT_NEAR(images[0].prior_t.z(), kGpsA.z(), 1e-6);

  const MapperInput input = LoadMapperInput(db);
  const SfmImage& first = input.scene.images.at(1);
  EXPECT_EQ(first.prior_sigma, Eigen::Vector3d(2, 2, 3));
  EXPECT_EQ(first.exposure, input.scene.images.at(2).exposure);
  EXPECT_GE(first.exposure, 1);
  EXPECT_EQ(input.scene.images.at(3).exposure, -1);  // alone in its frame
  EXPECT_FALSE(input.scene.images.at(4).prior_center.has_value());
}

}  // namespace
}  // namespace obsfm
