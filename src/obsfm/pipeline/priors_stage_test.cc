#include "obsfm/pipeline/priors_stage.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "obsfm/util/error.h"

namespace obsfm {
namespace {

const std::string kImages =
    std::string(OBSFM_TEST_DATA_DIR) + "/brighton_beach/images";

TEST(PriorsStage, ImagesAloneUseExif) {
  PriorsInput input;
  input.image_folder = kImages;
  const PriorBlock block = LoadPriors(input);
  EXPECT_EQ(block.images.size(), 18u);
  EXPECT_EQ(block.ground_source, "exif");
  EXPECT_NEAR(block.ground_z, 158.509, 1e-3);
}

TEST(PriorsStage, PosWithCamerasFromExif) {
  const auto dir = std::filesystem::temp_directory_path() / "obsfm_stage_pos";
  std::filesystem::create_directories(dir);
  const std::string pos = (dir / "pos.csv").string();
  std::ofstream(pos) << "image,lat,lon,alt\n"
                        "DJI_0018.JPG,46.8426070833,-91.9945598889,198.31\n"
                        "DJI_0019.JPG,46.8427,-91.99445,198.31\n";
  PriorsInput input;
  input.pos_path = pos;
  input.image_folder = kImages;
  const PriorBlock block = LoadPriors(input);
  ASSERT_EQ(block.images.size(), 2u);
  EXPECT_EQ(block.rig.cameras[block.images[0].camera].id, "FC300S");
  // Heading from the track; level platform: nadir camera.
  EXPECT_NEAR(block.images[0].pose.ViewingDirection().z(), -1.0, 1e-12);

  std::ofstream(pos) << "image,lat,lon,alt\nnope.jpg,46.84,-91.99,198\n";
  try {
    LoadPriors(input);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_NE(e.message().find("not in the image folder"), std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST(PriorsStage, InputCombinations) {
  PriorsInput input;
  EXPECT_THROW(input.Check(), InputError);
  input.pos_path = "pos.csv";
  EXPECT_THROW(input.Check(), InputError);
  input.rig_path = "rig.json";
  EXPECT_NO_THROW(input.Check());
}

}  // namespace
}  // namespace obsfm
