// Databases of COLMAP 4.1.1 (tests/data/colmap4, made by
// tools/make_colmap4_fixtures.sh) and of the 4.x schema obsfm writes.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "obsfm/io/database.h"
#include "obsfm/util/error.h"

namespace fs = std::filesystem;

namespace obsfm {
namespace {

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void Sql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error);
  const std::string message = error ? error : "";
  sqlite3_free(error);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << message;
}

int64_t Count(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  int64_t n = -1;
  if (sqlite3_open(path.c_str(), &db) == SQLITE_OK) {
    sqlite3_exec(
        db, sql.c_str(),
        [](void* out, int, char** values, char**) {
          *static_cast<int64_t*>(out) = values[0] ? std::atoll(values[0]) : -1;
          return 0;
        },
        &n, nullptr);
  }
  sqlite3_close(db);
  return n;
}

class DatabaseColmap4Test : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("obsfm_db4_" +
         std::string(
             ::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // A copy of a fixture, to be changed.
  std::string Fixture(const std::string& name) {
    const fs::path to = dir_ / name;
    fs::copy_file(fs::path(OBSFM_TEST_DATA_DIR) / "colmap4" / name, to);
    return to.string();
  }
  fs::path dir_;
};

TEST_F(DatabaseColmap4Test, ReadsWhatColmap4ExtractedAndMatched) {
  const std::string path = Fixture("brighton.db");
  const std::string before = FileBytes(path);
  {
    const Database db = Database::OpenExisting(path);
    EXPECT_EQ(db.schema(), DatabaseSchema::kColmap4);
    EXPECT_FALSE(db.layout().image_prior_columns);
    EXPECT_TRUE(db.layout().rigs_and_frames);
    EXPECT_TRUE(db.layout().typed_descriptors);
    EXPECT_TRUE(db.UsesFrames());
    const std::vector<DbImage> images = db.ReadImages();
    ASSERT_EQ(images.size(), 6u);
    EXPECT_EQ(images[0].name, "DJI_0018.JPG");
    for (const DbImage& image : images) {
      // The EXIF GPS of the Brighton block: 46.84 N, 91.99 W, about 198.5 m
      // (158.5 m take-off plus 40 m).
      EXPECT_EQ(image.prior_frame, PriorPositionFrame::kWgs84) << image.name;
      EXPECT_EQ(image.prior_coordinate_system, kCoordinateSystemWgs84);
      EXPECT_NEAR(image.prior_t.x(), 46.843, 0.005) << image.name;
      EXPECT_NEAR(image.prior_t.y(), -91.993, 0.005) << image.name;
      EXPECT_NEAR(image.prior_t.z(), 198.5, 1.0) << image.name;
      EXPECT_FALSE(image.prior_covariance.allFinite());
      EXPECT_FALSE(image.prior_q.allFinite());
      EXPECT_GE(image.frame_id, 1);
      const FeatureKeypoints keypoints = db.ReadKeypoints(image.image_id);
      EXPECT_GT(keypoints.size(), 100u);
      EXPECT_LE(keypoints.size(), 600u);  // 400, some at two orientations
      EXPECT_EQ(db.ReadDescriptors(image.image_id).rows(),
                static_cast<Eigen::Index>(keypoints.size()));
    }
    const auto one = db.ReadImage("DJI_0020.JPG");
    ASSERT_TRUE(one.has_value());
    EXPECT_EQ(one->prior_t, images[2].prior_t);
    EXPECT_EQ(one->frame_id, images[2].frame_id);
    size_t verified = 0;
    for (const VerifiedPair& pair : db.ReadVerifiedPairs()) {
      if (!pair.inlier_matches.empty()) ++verified;
    }
    EXPECT_EQ(verified, 5u);
    const std::vector<DbFrame> frames = db.ReadFrames();
    EXPECT_EQ(frames.size(), 6u);
    EXPECT_EQ(db.ReadRigs().size(), 1u);
    EXPECT_FALSE(db.ReadInfo(kPriorPositionsKey).has_value());
  }
  // Reading wrote nothing: no obsfm table, the same bytes.
  EXPECT_EQ(Count(path,
                  "SELECT COUNT(*) FROM sqlite_master WHERE name LIKE "
                  "'obsfm_%';"),
            0);
  EXPECT_EQ(FileBytes(path), before);
}

TEST_F(DatabaseColmap4Test, NamesDescriptorsThatAreNotSift) {
  const std::string path = Fixture("brighton.db");
  Sql(path, "UPDATE descriptors SET type = 2 WHERE image_id = 3;");
  const Database db = Database::OpenExisting(path);
  EXPECT_EQ(db.ReadDescriptors(2).cols(), 128);
  try {
    db.ReadDescriptors(3);
    FAIL() << "read ALIKED descriptors as SIFT";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ALIKED_N32 descriptors, not SIFT"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(DatabaseColmap4Test, ReadsTheRigAndItsFrames) {
  const Database db = Database::OpenExisting(Fixture("rig.db"));
  const std::vector<DbRig> rigs = db.ReadRigs();
  ASSERT_EQ(rigs.size(), 1u);
  EXPECT_EQ(rigs[0].rig_id, 3);
  EXPECT_EQ(rigs[0].ref_camera_id, 1);
  ASSERT_EQ(rigs[0].cameras.size(), 1u);
  EXPECT_EQ(rigs[0].cameras[0].first, 2);
  ASSERT_TRUE(rigs[0].cameras[0].second.has_value());
  const Rigid3d& b_from_a = *rigs[0].cameras[0].second;
  // As the fixture's rig configuration gave it: 45 deg about y.
  EXPECT_NEAR(Eigen::AngleAxisd(b_from_a.rotation).angle(), M_PI / 4, 1e-12);
  EXPECT_NEAR(std::abs(Eigen::AngleAxisd(b_from_a.rotation).axis().y()), 1,
              1e-12);
  EXPECT_TRUE(b_from_a.translation.isApprox(Eigen::Vector3d(0.1, -0.2, 0.05)));
  EXPECT_EQ(db.RigOfCamera(1), 3);
  EXPECT_EQ(db.RigOfCamera(2), 3);
  EXPECT_FALSE(db.RigOfCamera(7).has_value());
  const std::vector<DbFrame> frames = db.ReadFrames();
  ASSERT_EQ(frames.size(), 3u);
  std::map<int64_t, std::string> names;
  for (const DbImage& image : db.ReadImages())
    names[image.image_id] = image.name;
  for (const DbFrame& frame : frames) {
    EXPECT_EQ(frame.rig_id, 3);
    ASSERT_EQ(frame.image_ids.size(), 2u);
    // One exposure: a/fK.jpg with b/fK.jpg.
    EXPECT_EQ(names[frame.image_ids[0]].substr(2),
              names[frame.image_ids[1]].substr(2));
  }
}

// A newer or foreign schema is refused with what did not fit, and the file
// is left as it was.
TEST_F(DatabaseColmap4Test, RefusesASchemaItDoesNotKnow) {
  const std::string path = Fixture("brighton.db");
  Sql(path,
      "ALTER TABLE images ADD COLUMN timestamp INTEGER; DROP TABLE "
      "frame_data;");
  const std::string before = FileBytes(path);
  try {
    Database::OpenExisting(path);
    FAIL() << "opened a database of an unknown schema";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("images has column(s) timestamp"), std::string::npos)
        << what;
    EXPECT_NE(what.find("no table(s) frame_data"), std::string::npos) << what;
  }
  EXPECT_EQ(FileBytes(path), before);
}

TEST_F(DatabaseColmap4Test, KeepsTheSchemaADatabaseHas) {
  const std::string path = Fixture("brighton.db");
  EXPECT_THROW(Database::Open(path, DatabaseSchema::kColmap38), InputError);
  EXPECT_EQ(Database::Open(path, DatabaseSchema::kColmap4).schema(),
            DatabaseSchema::kColmap4);
  const std::string fresh = (dir_ / "new.db").string();
  EXPECT_EQ(Database::Open(fresh).schema(), DatabaseSchema::kColmap38);
  EXPECT_THROW(Database::Open(fresh, DatabaseSchema::kColmap4), InputError);
}

// A COLMAP 4 database continued: the image, its pose prior with gravity,
// obsfm's rotation, a frame of its rig, typed descriptors; all read back.
TEST_F(DatabaseColmap4Test, ContinuesAColmap4Database) {
  const std::string path = Fixture("brighton.db");
  Database db = Database::OpenExisting(path);
  DbImage image;
  image.name = "DJI_0024.JPG";
  image.camera_id = 1;
  image.prior_t = Eigen::Vector3d(46.8431, -91.9932, 198.4);
  image.prior_frame = PriorPositionFrame::kWgs84;
  image.prior_covariance = Eigen::Vector3d(1, 1, 2.25).asDiagonal();
  // Looking straight down, the image's top to the north.
  const Eigen::Quaterniond nadir(
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  image.prior_q = Eigen::Vector4d(nadir.w(), nadir.x(), nadir.y(), nadir.z());
  const int64_t id = db.WriteImage(image);
  EXPECT_EQ(id, 7);
  const auto rig = db.RigOfCamera(1);
  ASSERT_TRUE(rig.has_value());
  const int64_t frame = db.WriteFrame({-1, *rig, {id}});
  FeatureDescriptors descriptors(2, 128);
  descriptors.setConstant(7);
  db.WriteDescriptors(id, descriptors);

  const auto back = db.ReadImage("DJI_0024.JPG");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->prior_frame, PriorPositionFrame::kWgs84);
  EXPECT_EQ(back->prior_t, image.prior_t);
  EXPECT_EQ(back->prior_covariance, image.prior_covariance);
  EXPECT_TRUE(back->prior_q.isApprox(image.prior_q));
  // Down in the camera frame of a nadir image is its optical axis, +z.
  EXPECT_TRUE(back->prior_gravity.isApprox(Eigen::Vector3d(0, 0, 1)));
  EXPECT_EQ(back->frame_id, frame);
  EXPECT_EQ(db.ReadDescriptors(id), descriptors);
  EXPECT_EQ(Count(path, "SELECT type FROM descriptors WHERE image_id = 7;"),
            kDescriptorTypeSift);
  EXPECT_EQ(Count(path,
                  "SELECT coordinate_system FROM pose_priors WHERE "
                  "corr_data_id = 7;"),
            kCoordinateSystemWgs84);
  EXPECT_EQ(Count(path, "SELECT COUNT(*) FROM images;"), 7);
}

// A 3.8 database that COLMAP 4 opened: its prior columns stay, 4.x's tables
// are added empty and the descriptors typed (what COLMAP 4 does to it).
TEST_F(DatabaseColmap4Test, ReadsAndContinuesA38DatabaseColmap4Opened) {
  const std::string path = (dir_ / "upgraded.db").string();
  {
    Database db = Database::Open(path);
    DbCamera camera;
    camera.width = camera.height = 100;
    camera.params = {100, 50, 50, 0};
    camera.model = static_cast<int>(CameraModelId::kSimpleRadial);
    DbImage image;
    image.name = "a.jpg";
    image.camera_id = db.WriteCamera(camera);
    image.prior_t = Eigen::Vector3d(1, 2, 3);
    db.WriteImage(image);
  }
  Sql(path,
      "CREATE TABLE rigs (rig_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, "
      "ref_sensor_id INTEGER NOT NULL, ref_sensor_type INTEGER NOT NULL);"
      "CREATE TABLE rig_sensors (rig_id INTEGER NOT NULL, sensor_id INTEGER "
      "NOT NULL, sensor_type INTEGER NOT NULL, sensor_from_rig BLOB);"
      "CREATE TABLE frames (frame_id INTEGER PRIMARY KEY AUTOINCREMENT NOT "
      "NULL, rig_id INTEGER NOT NULL);"
      "CREATE TABLE frame_data (frame_id INTEGER NOT NULL, data_id INTEGER "
      "NOT NULL, sensor_id INTEGER NOT NULL, sensor_type INTEGER NOT NULL);"
      "CREATE TABLE pose_priors (pose_prior_id INTEGER PRIMARY KEY NOT NULL, "
      "corr_data_id INTEGER NOT NULL, corr_sensor_id INTEGER NOT NULL, "
      "corr_sensor_type INTEGER NOT NULL, position BLOB, position_covariance "
      "BLOB, gravity BLOB, coordinate_system INTEGER NOT NULL);"
      "CREATE UNIQUE INDEX pose_prior_data_assignment ON "
      "pose_priors(corr_data_id, corr_sensor_id, corr_sensor_type);"
      "ALTER TABLE descriptors ADD COLUMN type INTEGER NOT NULL DEFAULT 0;");
  Database db = Database::OpenExisting(path);
  EXPECT_EQ(db.schema(), DatabaseSchema::kColmap38);
  EXPECT_TRUE(db.layout().rigs_and_frames);
  EXPECT_TRUE(db.layout().typed_descriptors);
  EXPECT_FALSE(db.UsesFrames());
  const auto a = db.ReadImage("a.jpg");
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(a->prior_t, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(a->prior_frame, PriorPositionFrame::kUnstated);
  DbImage b;
  b.name = "b.jpg";
  b.camera_id = a->camera_id;
  b.prior_t = Eigen::Vector3d(4, 5, 6);
  db.WriteImage(b);
  // Both: 3.8's columns for obsfm and COLMAP 3.8, pose_priors for COLMAP 4
  // (obsfm's ENU metres as CARTESIAN).
  EXPECT_EQ(db.ReadImage("b.jpg")->prior_t, Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(Count(path,
                  "SELECT coordinate_system FROM pose_priors WHERE "
                  "corr_data_id = 2;"),
            kCoordinateSystemCartesian);
}

// The 4.x tables obsfm creates are COLMAP 4.1.1's, compared with its
// database_creator's where it is installed.
TEST_F(DatabaseColmap4Test, CreatesColmap4sSchema) {
  const std::string path = (dir_ / "ours.db").string();
  Database::Open(path, DatabaseSchema::kColmap4);
  EXPECT_EQ(Count(path,
                  "SELECT COUNT(*) FROM sqlite_master WHERE name LIKE "
                  "'obsfm_%';"),
            0);
  if (std::system("command -v colmap4 > /dev/null 2>&1") != 0 ||
      std::system("command -v sqlite3 > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "colmap4 or sqlite3 is not installed";
  }
  const std::string reference = (dir_ / "colmap4.db").string();
  ASSERT_EQ(std::system(("QT_QPA_PLATFORM=offscreen colmap4 database_creator "
                         "--database_path " +
                         reference + " --log_target stderr > /dev/null 2>&1")
                            .c_str()),
            0);
  const std::string dump = path + ".schema", ref_dump = reference + ".schema";
  std::system(
      ("sqlite3 " + path + " .schema | sed 's/IF NOT EXISTS //' > " + dump)
          .c_str());
  std::system(("sqlite3 " + reference + " .schema > " + ref_dump).c_str());
  EXPECT_EQ(std::system(("diff " + dump + " " + ref_dump).c_str()), 0);
}

}  // namespace
}  // namespace obsfm
