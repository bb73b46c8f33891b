#include "obsfm/io/database.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <filesystem>

#include "obsfm/util/error.h"

namespace obsfm {
namespace {

class DatabaseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ =
        (std::filesystem::temp_directory_path() /
         ("obsfm_db_" +
          std::string(
              ::testing::UnitTest::GetInstance()->current_test_info()->name()) +
          ".db"))
            .string();
    std::filesystem::remove(path_);
  }
  void TearDown() override { std::filesystem::remove(path_); }
  std::string path_;
};

TEST_F(DatabaseTest, PairIdFollowsColmap) {
  EXPECT_EQ(Database::PairId(1, 2), 2147483647ull + 2);
  EXPECT_EQ(Database::PairId(2, 1), 2147483647ull + 2);
  EXPECT_EQ(Database::PairId(7, 300), 7ull * 2147483647 + 300);
  EXPECT_EQ(Database::ImagePair(7ull * 2147483647 + 300),
            (std::pair<int64_t, int64_t>(7, 300)));
}

TEST_F(DatabaseTest, RoundTripsEveryTable) {
  {
    Database db = Database::Open(path_);
    DbCamera camera;
    camera.width = 6000;
    camera.height = 4000;
    camera.params = {3500,  3500,   3000, 2000, -0.1, 0.05,
                     0.001, -0.002, 0.01, 0,    0,    0};
    camera.prior_focal_length = true;
    const int64_t camera_id = db.WriteCamera(camera);
    EXPECT_EQ(camera_id, 1);
    DbImage a;
    a.name = "a.jpg";
    a.camera_id = camera_id;
    a.prior_t = Eigen::Vector3d(10, 20, 150);
    DbImage b = a;
    b.name = "sub/b.jpg";
    b.prior_t.setConstant(std::nan(""));
    const int64_t ia = db.WriteImage(a), ib = db.WriteImage(b);
    EXPECT_EQ(ia, 1);
    EXPECT_EQ(ib, 2);
    EXPECT_THROW(db.WriteImage(a), std::runtime_error);  // name is UNIQUE

    FeatureKeypoints keypoints = {
        FeatureKeypoint::FromScaleOrientation(1.5f, 2.5f, 3, 0.5f),
        {10, 20, 1, 0, 0, 1}};
    FeatureDescriptors descriptors(2, 128);
    for (int i = 0; i < descriptors.size(); ++i)
      descriptors.data()[i] = i % 251;
    DatabaseTransaction transaction(db);
    db.WriteKeypoints(ia, keypoints);
    db.WriteDescriptors(ia, descriptors);
    transaction.Commit();
    // Matches given as (b, a) are stored for (a, b) with swapped columns.
    db.WriteMatches(ib, ia, {{5, 0}, {6, 1}});
    TwoViewGeometry g;
    g.config = TwoViewConfig::kCalibrated;
    g.inlier_matches = {{0, 5}};
    g.F << 0, -1, 2, 1, 0, -3, -2, 3, 0;
    g.E = g.F;
    g.H = Eigen::Matrix3d::Identity() * 2;
    const Eigen::Quaterniond q(
        Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
    g.qvec = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    g.tvec = Eigen::Vector3d(1, 0, 0);
    db.WriteTwoViewGeometry(ia, ib, g);
  }
  const Database db = Database::Open(path_);
  const auto cameras = db.ReadCameras();
  ASSERT_EQ(cameras.size(), 1u);
  EXPECT_EQ(cameras[0].params.size(), 12u);
  EXPECT_DOUBLE_EQ(cameras[0].params[4], -0.1);
  EXPECT_TRUE(cameras[0].prior_focal_length);
  const auto a = db.ReadImage("a.jpg");
  ASSERT_TRUE(a);
  EXPECT_DOUBLE_EQ(a->prior_t.z(), 150);
  EXPECT_TRUE(std::isnan(a->prior_q[0]));
  EXPECT_TRUE(std::isnan(db.ReadImage("sub/b.jpg")->prior_t.x()));
  EXPECT_FALSE(db.ReadImage("missing.jpg"));
  EXPECT_EQ(db.ReadImages().size(), 2u);

  const FeatureKeypoints k = db.ReadKeypoints(1);
  ASSERT_EQ(k.size(), 2u);
  EXPECT_FLOAT_EQ(k[0].x, 1.5f);
  EXPECT_NEAR(k[0].Scale(), 3.0f, 1e-5);
  EXPECT_NEAR(k[0].Orientation(), 0.5f, 1e-6);
  EXPECT_EQ(db.ReadDescriptors(1)(1, 3), (128 + 3) % 251);
  EXPECT_TRUE(db.HasKeypoints(1));
  EXPECT_FALSE(db.HasKeypoints(2));

  EXPECT_EQ(db.ReadMatches(1, 2), (FeatureMatches{{0, 5}, {1, 6}}));
  EXPECT_EQ(db.ReadMatches(2, 1), (FeatureMatches{{5, 0}, {6, 1}}));
  EXPECT_TRUE(db.HasMatches(2, 1));
  const TwoViewGeometry g12 = db.ReadTwoViewGeometry(1, 2);
  EXPECT_EQ(g12.config, TwoViewConfig::kCalibrated);
  EXPECT_EQ(g12.inlier_matches, (FeatureMatches{{0, 5}}));
  EXPECT_DOUBLE_EQ(g12.F(0, 2), 2);  // row-major blob
  // Read the other way round: the inverse geometry.
  const TwoViewGeometry g21 = db.ReadTwoViewGeometry(2, 1);
  EXPECT_TRUE(g21.F.isApprox(g12.F.transpose()));
  EXPECT_TRUE(g21.H.isApprox(Eigen::Matrix3d::Identity() * 0.5));
  EXPECT_EQ(g21.inlier_matches, (FeatureMatches{{5, 0}}));
  EXPECT_NEAR(g21.tvec.norm(), 1.0, 1e-12);
  EXPECT_EQ(db.NumRows("images"), 2u);
}

TEST_F(DatabaseTest, UpdatesACameraInPlace) {
  Database db = Database::Open(path_);
  DbCamera camera;
  camera.width = 1200;
  camera.height = 900;
  camera.params = {935, 935, 600, 450, 0.178, -0.475, 0, 0, 0.402, 0, 0, 0};
  camera.camera_id = db.WriteCamera(camera);
  camera.params[0] = camera.params[1] = 1122;
  camera.prior_focal_length = true;
  db.UpdateCamera(camera);
  const auto cameras = db.ReadCameras();
  ASSERT_EQ(cameras.size(), 1u);
  EXPECT_EQ(cameras[0].params, camera.params);
  EXPECT_TRUE(cameras[0].prior_focal_length);
  camera.camera_id = 7;
  EXPECT_THROW(db.UpdateCamera(camera), std::runtime_error);
}

// SQL on the file itself, as a hand edit would be.
void ExecuteSql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
      << sqlite3_errmsg(db);
  sqlite3_close(db);
}

TEST_F(DatabaseTest, CameraReadoutsRoundTripAndABadRowIsNamed) {
  {
    Database db = Database::Open(path_);
    EXPECT_TRUE(db.ReadCameraReadouts().empty());
    db.WriteCameraReadout(3, {0.0475, "xmp"});
    db.WriteCameraReadout(1, {0.033, "table"});
    db.WriteCameraReadout(3, {0.05, "rig"});  // replaces
  }
  {
    const Database db = Database::Open(path_);
    const auto readouts = db.ReadCameraReadouts();
    ASSERT_EQ(readouts.size(), 2u);
    EXPECT_EQ(readouts.at(1).readout_s, 0.033);
    EXPECT_EQ(readouts.at(1).source, "table");
    EXPECT_EQ(readouts.at(3).readout_s, 0.05);
    EXPECT_EQ(readouts.at(3).source, "rig");
  }
  for (const char* row :
       {"'2', '-0.01 rig'", "'2', '7 rig'", "'x', '0.03 rig'", "'2', 'fast'"}) {
    ExecuteSql(path_, std::string("INSERT OR REPLACE INTO "
                                  "obsfm_camera_readouts VALUES (") +
                          row + ");");
    const Database db = Database::Open(path_);
    try {
      db.ReadCameraReadouts();
      ADD_FAILURE() << "no error for " << row;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path_);
      EXPECT_NE(e.message().find("obsfm_camera_readouts"), std::string::npos)
          << e.what();
    }
    ExecuteSql(path_,
               "DELETE FROM obsfm_camera_readouts WHERE camera_id != '1' AND "
               "camera_id != '3';");
  }
}

TEST_F(DatabaseTest, DeletesPairsNotKept) {
  Database db = Database::Open(path_);
  DbCamera camera;
  camera.width = 100;
  camera.height = 100;
  camera.params = {100, 100, 50, 50, 0, 0, 0, 0, 0, 0, 0, 0};
  const int64_t c = db.WriteCamera(camera);
  std::vector<int64_t> ids;
  for (const char* name : {"a.jpg", "b.jpg", "c.jpg"}) {
    DbImage image;
    image.name = name;
    image.camera_id = c;
    ids.push_back(db.WriteImage(image));
  }
  const FeatureMatches matches = {{0, 1}, {2, 3}};
  TwoViewGeometry geometry;
  geometry.config = TwoViewConfig::kCalibrated;
  geometry.inlier_matches = matches;
  for (auto [i, j] : {std::pair{0, 1}, {0, 2}, {1, 2}}) {
    db.WriteMatches(ids[i], ids[j], matches);
    db.WriteTwoViewGeometry(ids[i], ids[j], geometry);
  }
  EXPECT_EQ(db.DeletePairsNotIn({Database::PairId(ids[0], ids[2])}), 2u);
  EXPECT_EQ(db.NumRows("matches"), 1u);
  EXPECT_EQ(db.NumRows("two_view_geometries"), 1u);
  EXPECT_TRUE(db.HasMatches(ids[0], ids[2]));
  EXPECT_FALSE(db.HasTwoViewGeometry(ids[0], ids[1]));
  db.DeleteAllMatches();
  EXPECT_EQ(db.NumRows("matches"), 0u);
  EXPECT_EQ(db.NumRows("two_view_geometries"), 0u);
  EXPECT_EQ(db.ReadImages().size(), 3u);
}

TEST_F(DatabaseTest, UncommittedTransactionIsRolledBack) {
  Database db = Database::Open(path_);
  DbCamera camera;
  camera.width = camera.height = 10;
  camera.params = {10, 5, 5, 0};
  camera.model = static_cast<int>(CameraModelId::kSimpleRadial);
  db.WriteCamera(camera);
  {
    DatabaseTransaction transaction(db);
    db.WriteCamera(camera);
  }
  EXPECT_EQ(db.NumRows("cameras"), 1u);
}

TEST_F(DatabaseTest, SchemaIsColmaps) {
  if (std::system("command -v colmap > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "colmap is not installed";
  }
  // obsfm's own tables come with its first note.
  Database::Open(path_).WriteInfo("note", "1");
  const std::string reference = path_ + ".colmap.db";
  std::filesystem::remove(reference);
  ASSERT_EQ(std::system(("QT_QPA_PLATFORM=offscreen colmap database_creator "
                         "--database_path " +
                         reference + " > /dev/null 2>&1")
                            .c_str()),
            0);
  const std::string dump = path_ + ".schema";
  const std::string ref_dump = reference + ".schema";
  // The same tables as COLMAP's (compared with sqlite3 when present) and
  // obsfm's own beside them, and COLMAP opens and cleans ours.
  if (std::system("command -v sqlite3 > /dev/null 2>&1") == 0) {
    EXPECT_EQ(std::system(("sqlite3 " + path_ +
                           " .schema | grep -q 'CREATE TABLE obsfm_info'")
                              .c_str()),
              0);
    std::system(("sqlite3 " + path_ +
                 " .schema | grep -v obsfm_ | sed 's/IF NOT EXISTS //' > " +
                 dump)
                    .c_str());
    std::system(("sqlite3 " + reference + " .schema > " + ref_dump).c_str());
    EXPECT_EQ(
        std::system(
            ("diff -q " + dump + " " + ref_dump + " > /dev/null").c_str()),
        0);
  }
  EXPECT_EQ(std::system(("QT_QPA_PLATFORM=offscreen colmap database_cleaner "
                         "--database_path " +
                         path_ + " --type all > /dev/null 2>&1")
                            .c_str()),
            0);
  for (const auto& p : {reference, dump, ref_dump}) std::filesystem::remove(p);
}

}  // namespace
}  // namespace obsfm
