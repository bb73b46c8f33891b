#include "obsfm/pipeline/extract_stage.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "obsfm/io/database.h"
#include "obsfm/testing/test_dir.h"
#include "obsfm/util/error.h"

namespace fs = std::filesystem;

namespace obsfm {
namespace {

const std::string kImages =
    std::string(OBSFM_TEST_DATA_DIR) + "/brighton_beach/images";

class ExtractStageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir_ / "images");
    for (const char* name : {"DJI_0018.JPG", "DJI_0019.JPG", "DJI_0020.JPG"}) {
      fs::copy(kImages + "/" + name, dir_ / "images" / name);
    }
  }
  ScopedTestDir dir_;
};

// Another flight's images under the same names: the database's features
// are not theirs. Refused, naming the images, with the database unchanged.
TEST_F(ExtractStageTest, OtherFilesUnderTheSameNamesAreRefused) {
  PriorsInput input;
  input.image_folder = (dir_ / "images").string();
  const std::string db_path = (dir_ / "database.db").string();
  ExtractionOptions options;
  options.sift.max_image_size = 320;
  ASSERT_EQ(ExtractFeatures(input, db_path, options).images_extracted, 3u);
  // The same files again: nothing to do.
  EXPECT_EQ(ExtractFeatures(input, db_path, options).images_already_done, 3u);
  fs::copy(kImages + "/DJI_0021.JPG", dir_ / "images" / "DJI_0019.JPG",
           fs::copy_options::overwrite_existing);
  try {
    ExtractFeatures(input, db_path, options);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), db_path);
    EXPECT_NE(e.message().find("holds the features of other files under "
                               "these names (DJI_0019.JPG;"),
              std::string::npos)
        << e.message();
  }
  EXPECT_EQ(Database::Open(db_path).NumRows("keypoints"), 3u);
}

TEST_F(ExtractStageTest, ExifImagesIntoTheDatabaseAndResume) {
  PriorsInput input;
  input.image_folder = (dir_ / "images").string();
  const std::string db_path = (dir_ / "database.db").string();
  ExtractionOptions options;
  options.num_threads = 2;
  const ExtractionSummary first = ExtractFeatures(input, db_path, options);
  EXPECT_EQ(first.images_total, 3u);
  EXPECT_EQ(first.images_extracted, 3u);
  EXPECT_TRUE(first.priors);
  EXPECT_EQ(first.backend, "cpu");
  {
    const Database db = Database::Open(db_path);
    const auto cameras = db.ReadCameras();
    ASSERT_EQ(cameras.size(), 1u);
    // No distortion known: SIMPLE_RADIAL, the model COLMAP's own
    // extraction makes (FULL_OPENCV made its mapper refine twelve
    // parameters from nothing).
    EXPECT_EQ(cameras[0].model, 2);
    EXPECT_EQ(cameras[0].width, 640);
    EXPECT_NEAR(cameras[0].params[0], 20.0 / 35.0 * 640.0, 1e-9);
    EXPECT_TRUE(cameras[0].prior_focal_length);
    const auto image = db.ReadImage("DJI_0018.JPG");
    ASSERT_TRUE(image);
    // Prior position: the ENU centre, about 40 m above the take-off point.
    EXPECT_NEAR(image->prior_t.z(), 198.3, 0.1);
    EXPECT_NEAR(Eigen::Vector4d(image->prior_q).norm(), 1.0, 1e-9);
    size_t stored = 0;
    for (const auto& i : db.ReadImages())
      stored += db.ReadKeypoints(i.image_id).size();
    EXPECT_EQ(stored, first.features);
    EXPECT_GT(first.features, 3u * 1000);
  }
  // A rerun skips everything.
  const ExtractionSummary again = ExtractFeatures(input, db_path, options);
  EXPECT_EQ(again.images_extracted, 0u);
  EXPECT_EQ(again.images_already_done, 3u);
}

TEST_F(ExtractStageTest, CamerasAndPriorsFromRigAndPos) {
  std::ofstream(dir_ / "rig.json") << R"({"cameras": [{"id": "P3", "width": 640,
    "height": 360, "focal_px": 380, "cx": 321, "cy": 179, "k1": -0.01,
    "image_pattern": "DJI_*.JPG"}], "ground_elevation": 0})";
  std::ofstream(dir_ / "pos.csv") << "image,x,y,z,yaw,pitch,roll\n"
                                     "DJI_0018.JPG,0,0,40,45,0,0\n"
                                     "DJI_0019.JPG,7,7,40,45,0,0\n"
                                     "DJI_0020.JPG,14,14,40,45,0,0\n";
  PriorsInput input;
  input.image_folder = (dir_ / "images").string();
  input.pos_path = (dir_ / "pos.csv").string();
  input.rig_path = (dir_ / "rig.json").string();
  const std::string db_path = (dir_ / "database.db").string();
  const ExtractionOptions defaults;
  const ExtractionSummary s = ExtractFeatures(input, db_path, defaults);
  EXPECT_EQ(s.images_extracted, 3u);
  const Database db = Database::Open(db_path);
  const auto cameras = db.ReadCameras();
  ASSERT_EQ(cameras.size(), 1u);
  EXPECT_EQ(cameras[0].model, 2);  // SIMPLE_RADIAL holds k1 alone
  EXPECT_EQ(cameras[0].params, (std::vector<double>{380, 321, 179, -0.01}));
  const auto image = db.ReadImage("DJI_0019.JPG");
  ASSERT_TRUE(image);
  EXPECT_TRUE(image->prior_t.isApprox(Eigen::Vector3d(7, 7, 40)));
  // Heading 45, level, nadir: the camera looks down, image top north-east.
  const Eigen::Matrix3d r =
      Eigen::Quaterniond(image->prior_q[0], image->prior_q[1],
                         image->prior_q[2], image->prior_q[3])
          .toRotationMatrix();
  EXPECT_NEAR(r.row(2).z(), -1.0, 1e-9);  // optical axis in ENU
  const Eigen::Vector3d top = -r.row(1).transpose();
  EXPECT_NEAR(top.x(), std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(top.y(), std::sqrt(0.5), 1e-9);
}

TEST_F(ExtractStageTest, BadImagesAreSkippedAndListed) {
  std::ofstream(dir_ / "images" / "truncated.jpg") << "\xFF\xD8\xFF not really";
  cv::Mat tiny(10, 10, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::imwrite((dir_ / "images" / "tiny.png").string(), tiny);
  cv::imwrite((dir_ / "images" / "blank.png").string(),
              cv::Mat(100, 120, CV_8UC3, cv::Scalar(90, 90, 90)));
  PriorsInput input;
  input.image_folder = (dir_ / "images").string();
  const ExtractionOptions defaults;
  const ExtractionSummary s =
      ExtractFeatures(input, (dir_ / "database.db").string(), defaults);
  // No GPS in the PNGs: no priors; cameras from EXIF or defaults.
  EXPECT_FALSE(s.priors);
  EXPECT_EQ(s.images_total, 5u);      // the truncated file is not an image
  EXPECT_EQ(s.images_extracted, 4u);  // the blank image has zero features
  ASSERT_EQ(s.skipped.size(), 2u);
  std::set<std::string> names;
  for (const auto& [name, why] : s.skipped) names.insert(name);
  EXPECT_TRUE(names.count("truncated.jpg"));
  EXPECT_TRUE(names.count("tiny.png"));
  const Database db = Database::Open((dir_ / "database.db").string());
  EXPECT_EQ(db.ReadKeypoints(db.ReadImage("blank.png")->image_id).size(), 0u);
}

TEST(ExtractMemory, ThreadsFitTheBudget) {
  SiftExtractionOptions sift;
  // 4000x2250 is detected at 3200x1800; its octaves are tiled in 1024 px
  // cores with 82 px margins: decode 4 B x 9 Mpx, detection image 11 B x
  // 5.76 Mpx, one tile's scale space 88 B x 1188^2.
  EXPECT_EQ(EstimateSiftBytes(4000, 2250, sift),
            size_t(4.0 * 9e6 + 11.0 * 5.76e6 + 88.0 * 1188 * 1188));
  // 640x360 upsampled is 1280x720: its first octave is 1188 x 720.
  EXPECT_EQ(EstimateSiftBytes(640, 360, sift),
            size_t(4.0 * 230400 + 11.0 * 230400 + 88.0 * 1188 * 720));
  sift.first_octave = 0;
  EXPECT_EQ(EstimateSiftBytes(640, 360, sift),
            size_t(4.0 * 230400 + 11.0 * 230400 + 88.0 * 640 * 360));
  sift.first_octave = -1;
  sift.tile_size = 0;  // whole octaves, as COLMAP
  EXPECT_EQ(EstimateSiftBytes(4000, 2250, sift),
            size_t(4.0 * 9e6 + 11.0 * 5.76e6 + 88.0 * 6400 * 3600));
  EXPECT_EQ(ThreadsWithinMemory(16, 2000, 9000), 4);
  EXPECT_EQ(ThreadsWithinMemory(2, 2000, 9000), 2);
  EXPECT_EQ(ThreadsWithinMemory(8, 20000, 9000), 1);  // never zero
}

TEST_F(ExtractStageTest, ExplicitUnavailableBackendIsAnError) {
  PriorsInput input;
  input.image_folder = (dir_ / "images").string();
  ExtractionOptions options;
  options.sift.compute.backend = ComputeBackend::kVulkan;
  EXPECT_THROW(ExtractFeatures(input, (dir_ / "d.db").string(), options),
               std::runtime_error);
  EXPECT_FALSE(fs::exists(dir_ / "d.db"));
}

}  // namespace
}  // namespace obsfm
