#include "obsfm/priors/exif_reader.h"

#include <gtest/gtest.h>

#include <exiv2/exiv2.hpp>
#include <filesystem>
#include <fstream>

#include "obsfm/priors/attitude.h"
#include "obsfm/priors/image_priors.h"
#include "obsfm/util/error.h"
#include "obsfm/util/text_file.h"

namespace obsfm {
namespace {

const std::string kImages =
    std::string(OBSFM_TEST_DATA_DIR) + "/brighton_beach/images";

// Expected values were read from the files with exiftool 12.57 (-n).
TEST(ExifReader, ReadsDjiPhantomMetadata) {
  const ImageMetadata m =
      ReadImageMetadata(kImages + "/DJI_0018.JPG", "DJI_0018.JPG");
  EXPECT_EQ(m.name, "DJI_0018.JPG");
  // The decoded size, not EXIF PixelXDimension (which says 4000 x 2250).
  EXPECT_EQ(m.width, 640);
  EXPECT_EQ(m.height, 360);
  EXPECT_EQ(m.make, "DJI");
  EXPECT_EQ(m.model, "FC300S");
  EXPECT_EQ(m.orientation, 1);
  EXPECT_NEAR(*m.latitude, 46.8426070833333, 1e-10);
  EXPECT_NEAR(*m.longitude, -91.9945598888889, 1e-10);
  EXPECT_NEAR(*m.altitude, 198.3089983, 1e-6);
  EXPECT_NEAR(*m.focal_mm, 3.6, 1e-12);
  EXPECT_NEAR(*m.focal_35mm, 20.0, 1e-12);
  ASSERT_TRUE(m.gimbal_ypr);
  EXPECT_TRUE(m.gimbal_ypr->isApprox(Eigen::Vector3d(45.0, -89.9, 0.0)));
  ASSERT_TRUE(m.flight_ypr);
  EXPECT_TRUE(m.flight_ypr->isApprox(Eigen::Vector3d(46.0, 1.8, 3.0)));
  EXPECT_NEAR(*m.relative_altitude, 39.8, 1e-12);
  EXPECT_NEAR(*m.absolute_altitude, 198.31, 1e-12);
  // COLMAP's rule: f35 / 35 * max(width, height).
  EXPECT_NEAR(FocalFromExif(m), 20.0 / 35.0 * 640.0, 1e-9);
}

TEST(ExifReader, AFocalNoLensHasIsNotKnown) {
  ImageMetadata m;
  m.width = 4000;
  m.height = 3000;
  EXPECT_FALSE(KnownFocalFromExif(m));  // no tags
  EXPECT_NEAR(FocalFromExif(m), 1.2 * 4000, 1e-9);
  m.focal_35mm = 20.0;
  EXPECT_NEAR(*KnownFocalFromExif(m), 20.0 / 35.0 * 4000, 1e-9);
  // A 35 mm equivalent of 1.4e11 mm: 1.6e13 px.
  m.focal_35mm = 1.4e11;
  EXPECT_FALSE(KnownFocalFromExif(m));
  EXPECT_NEAR(FocalFromExif(m), 1.2 * 4000, 1e-9);
  m.focal_35mm = 0.5;  // 57 px for a 4000 px image
  EXPECT_FALSE(KnownFocalFromExif(m));
  m.focal_35mm.reset();
  m.focal_mm = 3.6;
  m.focal_plane_px_per_mm = 640.0;  // 2304 px
  EXPECT_NEAR(*KnownFocalFromExif(m), 2304, 1e-9);
}

// EXIF dates as seconds since 1970 (checked against Python's
// calendar.timegm), with their sub-second digits; a camera without a clock
// writes zeros or blanks, which give no time.
TEST(ExifReader, CaptureTimes) {
  EXPECT_DOUBLE_EQ(*ExifCaptureTime("2016:06:23 16:31:59", ""), 1466699519.0);
  EXPECT_DOUBLE_EQ(*ExifCaptureTime("2016:06:23 16:31:59", "25"),
                   1466699519.25);
  EXPECT_DOUBLE_EQ(*ExifCaptureTime("2000:02:29 00:00:00", "007"),
                   951782400.007);
  EXPECT_FALSE(ExifCaptureTime("0000:00:00 00:00:00", ""));
  EXPECT_FALSE(ExifCaptureTime("    :  :     :  :  ", ""));
  EXPECT_FALSE(ExifCaptureTime("2016:06:23 16:31", ""));
  EXPECT_FALSE(ExifCaptureTime("2016:06:23 16:31:59", "2x"));
  const ImageMetadata m =
      ReadImageMetadata(kImages + "/DJI_0019.JPG", "DJI_0019.JPG");
  EXPECT_DOUBLE_EQ(*m.capture_time_s, 1466699519.0 + 7);
}

TEST(ExifReader, ReadsTheResavedImagesToo) {
  const ImageMetadata m =
      ReadImageMetadata(kImages + "/DJI_0024.JPG", "DJI_0024.JPG");
  EXPECT_NEAR(*m.latitude, 46.8428646110222, 1e-10);
  EXPECT_NEAR(*m.longitude, -91.9936966666667, 1e-10);
  EXPECT_TRUE(m.gimbal_ypr->isApprox(Eigen::Vector3d(-140.0, -89.9, 0.0)));
  EXPECT_NEAR(*m.relative_altitude, 39.9, 1e-12);
}

TEST(ExifReader, BlockFromTheFolder) {
  const ExifBlock block = ReadExifBlock(kImages, {2});
  ASSERT_EQ(block.pos.records.size(), 18u);
  EXPECT_EQ(block.pos.records.front().image, "DJI_0018.JPG");
  EXPECT_EQ(block.pos.records.back().image, "DJI_0035.JPG");
  EXPECT_TRUE(block.pos.geodetic);
  ASSERT_EQ(block.rig.cameras.size(), 1u);
  EXPECT_EQ(block.rig.cameras[0].id, "FC300S");
  EXPECT_EQ(block.rig.cameras[0].intrinsics.width, 640);
  // GPS altitude - RelativeAltitude = 158.509 m in every image.
  ASSERT_TRUE(block.rig.ground_elevation);
  EXPECT_NEAR(*block.rig.ground_elevation, 158.509, 1e-3);
  // The FC300S writes no readout time: the camera table's.
  EXPECT_DOUBLE_EQ(block.rig.cameras[0].readout_s, 0.033);
  EXPECT_EQ(block.rig.cameras[0].readout_source, "table");
  for (const PosRecord& r : block.pos.records) {
    EXPECT_EQ(r.attitude, AttitudeKind::kCameraGimbal);
    EXPECT_EQ(r.camera, "FC300S");
    EXPECT_TRUE(r.time_s) << r.image;
  }
  // 16:31:59 and 16:32:06.
  EXPECT_DOUBLE_EQ(*block.pos.records[1].time_s - *block.pos.records[0].time_s,
                   7.0);

  // Priors from EXIF: nadir cameras about 40 m above the take-off point.
  const PriorBlock priors = BuildPriorBlock(block.pos, block.rig, {}, kImages);
  EXPECT_EQ(priors.ground_source, "rig");
  const double focal = 20.0 / 35.0 * 640.0;
  for (size_t i = 0; i < priors.images.size(); ++i) {
    const ImagePrior& image = priors.images[i];
    const double height = image.pose.center.z() - priors.ground_z;
    EXPECT_NEAR(height, 40.0, 0.3) << image.name;
    ASSERT_TRUE(image.footprint.valid);
    const double expected_area = 640.0 * 360.0 * std::pow(height / focal, 2);
    EXPECT_NEAR(image.footprint.Area() / expected_area, 1.0, 0.01);
    // Gimbal pitch -89.9 or -90: the optical axis meets the ground
    // height * tan(90 + pitch) from the nadir point.
    const double off_nadir =
        (90.0 + block.pos.records[i].angles.y()) * M_PI / 180;
    EXPECT_NEAR(
        (image.footprint.axis_point - image.pose.center.head<2>()).norm(),
        height * std::tan(off_nadir), 1e-6);
  }
  // Image top toward the gimbal yaw: north-east for DJI_0018.
  const Eigen::Vector3d top = -priors.images[0].pose.WorldFromCam().col(1);
  EXPECT_NEAR(HeadingOfDirection(top.head<2>()), 45.0, 0.01);
  // The flight spans about 85 m by 85 m (lat 46.84228-46.84304,
  // lon -91.99456..-91.99346); footprints add about 70 m x 39 m.
  const Box2 extent = priors.FootprintExtent();
  EXPECT_GT(extent.Width(), 100.0);
  EXPECT_LT(extent.Width(), 200.0);
  EXPECT_GT(extent.Height(), 100.0);
  EXPECT_LT(extent.Height(), 200.0);
}

// The original, full-size images, where this checkout has ../shared.
TEST(ExifReader, OriginalImagesWhenPresent) {
  const std::string original =
      std::string(OBSFM_SOURCE_DIR) +
      "/../shared/data/brighton_beach/images/DJI_0018.JPG";
  if (!std::filesystem::exists(original)) {
    GTEST_SKIP() << "no ../shared/data/brighton_beach in this checkout";
  }
  const ImageMetadata m = ReadImageMetadata(original, "DJI_0018.JPG");
  EXPECT_EQ(m.width, 4000);
  EXPECT_EQ(m.height, 2250);
  EXPECT_NEAR(*m.latitude, 46.8426070833333, 1e-10);
  EXPECT_NEAR(FocalFromExif(m), 20.0 / 35.0 * 4000.0, 1e-9);
}

TEST(ExifReader, BadFilesAreNamed) {
  const auto dir = std::filesystem::temp_directory_path() / "obsfm_exif_bad";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "broken.jpg") << "this is not a JPEG";
  std::ofstream(dir / "notes.txt") << "not an image file: ignored";
  try {
    ReadExifBlock(dir.string(), {1});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir.string());
    EXPECT_NE(e.message().find("no readable images"), std::string::npos);
  }
  // With a good image beside it, the broken one is skipped and listed.
  std::filesystem::copy(kImages + "/DJI_0018.JPG", dir / "good.jpg");
  const ExifBlock block = ReadExifBlock(dir.string(), {1});
  ASSERT_EQ(block.pos.records.size(), 1u);
  EXPECT_EQ(block.pos.records[0].image, "good.jpg");
  ASSERT_EQ(block.unreadable.size(), 1u);
  EXPECT_EQ(block.unreadable[0].first, (dir / "broken.jpg").string());
  EXPECT_NE(block.unreadable[0].second.find("not a readable image"),
            std::string::npos);
  std::filesystem::remove(dir / "broken.jpg");
  std::filesystem::remove(dir / "good.jpg");
  EXPECT_THROW(ReadExifBlock(dir.string(), {1}), InputError);  // no images
  EXPECT_THROW(ListImageFiles((dir / "missing").string()), InputError);
  std::filesystem::remove_all(dir);
}

// A latitude out of range or a file cut short skips that image with its
// reason; the others are read.
TEST(ExifReader, OutOfRangeGpsAndTruncatedFilesSkipTheImage) {
  const auto dir = std::filesystem::temp_directory_path() / "obsfm_exif_range";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::filesystem::copy(kImages + "/DJI_0018.JPG", dir / "a_good.jpg");
  std::filesystem::copy(kImages + "/DJI_0018.JPG", dir / "b_lat.jpg");
  {
    auto image = Exiv2::ImageFactory::open((dir / "b_lat.jpg").string());
    image->readMetadata();
    image->exifData()["Exif.GPSInfo.GPSLatitude"] = "100/1 48/1 0/1";
    image->writeMetadata();
  }
  const std::string bytes = ReadFileBytes(kImages + "/DJI_0018.JPG");
  std::ofstream(dir / "c_cut.jpg", std::ios::binary)
      << bytes.substr(0, bytes.size() * 2 / 3);
  const ExifBlock block = ReadExifBlock(dir.string(), {1});
  ASSERT_EQ(block.pos.records.size(), 1u);
  EXPECT_EQ(block.pos.records[0].image, "a_good.jpg");
  ASSERT_EQ(block.unreadable.size(), 2u);
  EXPECT_EQ(block.unreadable[0].first, (dir / "b_lat.jpg").string());
  EXPECT_EQ(block.unreadable[0].second,
            "EXIF GPS latitude 100.8 is out of range [-90, 90]");
  EXPECT_EQ(block.unreadable[1].first, (dir / "c_cut.jpg").string());
  EXPECT_NE(block.unreadable[1].second.find("truncated"), std::string::npos)
      << block.unreadable[1].second;
  std::filesystem::remove_all(dir);
}

// Removes the GPS height tags of an image: EXIF GPSAltitude, and with
// `xmp_too` DJI's XMP AbsoluteAltitude.
void DropHeight(const std::filesystem::path& path, bool xmp_too) {
  auto image = Exiv2::ImageFactory::open(path.string());
  image->readMetadata();
  Exiv2::ExifData& exif = image->exifData();
  auto tag = exif.findKey(Exiv2::ExifKey("Exif.GPSInfo.GPSAltitude"));
  if (tag != exif.end()) exif.erase(tag);
  Exiv2::XmpData& xmp = image->xmpData();
  auto property = xmp.findKey(Exiv2::XmpKey("Xmp.drone-dji.AbsoluteAltitude"));
  if (xmp_too && property != xmp.end()) xmp.erase(property);
  image->writeMetadata();
}

TEST(ExifReader, AHeightMissingFromTheGpsIsTakenFromXmpOrTheOthers) {
  const auto dir = std::filesystem::temp_directory_path() / "obsfm_exif_alt";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::vector<std::string> names = {"DJI_0018.JPG", "DJI_0019.JPG",
                                          "DJI_0020.JPG"};
  for (const std::string& name : names) {
    std::filesystem::copy(kImages + "/" + name, dir / name);
  }
  const ExifBlock whole = ReadExifBlock(dir.string(), {1});
  DropHeight(dir / names[1], /*xmp_too=*/false);
  DropHeight(dir / names[2], /*xmp_too=*/true);
  const ExifBlock block = ReadExifBlock(dir.string(), {1});
  ASSERT_TRUE(block.has_gps);
  ASSERT_EQ(block.pos.records.size(), 3u);
  EXPECT_EQ(block.pos.records[0].position, whole.pos.records[0].position);
  // DJI_0019: XMP AbsoluteAltitude (a few cm from its GPSAltitude).
  ASSERT_TRUE(block.metadata[1].absolute_altitude);
  EXPECT_FALSE(block.metadata[1].altitude);
  EXPECT_EQ(block.pos.records[1].position.z(),
            *block.metadata[1].absolute_altitude);
  EXPECT_NEAR(block.pos.records[1].position.z(),
              whole.pos.records[1].position.z(), 1.0);
  // DJI_0020: neither; of two heights the median is the upper one.
  const double upper = std::max(block.pos.records[0].position.z(),
                                block.pos.records[1].position.z());
  EXPECT_EQ(block.pos.records[2].position.z(), upper);
  EXPECT_EQ(block.pos.records[2].position.head<2>(),
            whole.pos.records[2].position.head<2>());

  DropHeight(dir / names[0], /*xmp_too=*/true);
  DropHeight(dir / names[1], /*xmp_too=*/true);
  const ExifBlock none = ReadExifBlock(dir.string(), {1, false});
  EXPECT_FALSE(none.has_gps);
  EXPECT_EQ(none.no_gps_reason,
            "the images' GPS has latitude and longitude but no altitude "
            "(first: DJI_0018.JPG); give a POS file with heights");
  std::filesystem::remove_all(dir);
}

// Writes XMP Camera:LineReadoutTime (Pix4D's camera namespace, as Parrot
// writes it) into a copy of an image.
std::filesystem::path WithReadout(const std::string& value,
                                  const std::filesystem::path& dir) {
  const std::filesystem::path path = dir / "DJI_0018.JPG";
  std::filesystem::remove(path);
  std::filesystem::copy(kImages + "/DJI_0018.JPG", path);
  Exiv2::XmpProperties::registerNs("http://pix4d.com/camera/1.0/", "Camera");
  auto image = Exiv2::ImageFactory::open(path.string());
  image->readMetadata();
  image->xmpData()["Xmp.Camera.LineReadoutTime"] = value;
  image->writeMetadata();
  return path;
}

TEST(ExifReader, XmpLineReadoutTimeIsTheCamerasReadout) {
  const auto dir = std::filesystem::temp_directory_path() / "obsfm_exif_rs";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  WithReadout("47.5", dir);
  const ExifBlock block = ReadExifBlock(dir.string(), {1});
  ASSERT_EQ(block.rig.cameras.size(), 1u);
  EXPECT_DOUBLE_EQ(block.rig.cameras[0].readout_s, 0.0475);
  EXPECT_EQ(block.rig.cameras[0].readout_source, "xmp");

  for (const auto& [value, fragment] :
       {std::pair{"-3", "out of range [0, 1000] ms"},
        std::pair{"1500", "out of range [0, 1000] ms"},
        std::pair{"fast", "not a finite number"},
        std::pair{"nan", "not a finite number"}}) {
    const auto path = WithReadout(value, dir);
    try {
      ReadImageMetadata(path.string(), "DJI_0018.JPG");
      ADD_FAILURE() << "no error for " << value;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path.string());
      EXPECT_NE(e.message().find(fragment), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace obsfm
