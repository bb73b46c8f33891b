#include "obsfm/sfm/global/strained_images.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>

#include "obsfm/testing/synthetic_scene.h"

namespace obsfm {
namespace {

Eigen::Vector3d CenterOf(const Rigid3d& cam_from_world) {
  return cam_from_world.Inverse().translation;
}

SyntheticScene Block() {
  SyntheticSceneOptions o;
  o.strips = 3;
  o.exposures_per_strip = 8;
  o.num_points = 3000;
  return MakeSyntheticScene(o);
}

TEST(StrainedImages, NoneInAConvergedModel) {
  const SyntheticScene scene = Block();
  Reconstruction rec = ModelAtTruth(scene, 3);
  const StrainedImagesResult r = AdjustStrainedImages({}, &rec);
  // The 0.5 px noise of each coordinate: 0.71 px an observation.
  EXPECT_GT(r.median_rmse_px, 0.6);
  EXPECT_LT(r.median_rmse_px, 0.75);
  EXPECT_TRUE(r.strained.empty());
}

// The images of the first two exposures (a strip's corner) moved 0.78 m
// and turned 0.3 deg off their points, as a global adjustment that stopped
// early leaves a weakly tied corner: they are found, and the adjustment
// around them brings them back to the truth while the images beyond their
// neighbours stay where they were.
TEST(StrainedImages, ACornerMovedOffIsBroughtBack) {
  const SyntheticScene scene = Block();
  Reconstruction rec = ModelAtTruth(scene, 3);
  // The corner: the first exposure of the first strip and the next (20 m
  // on; the next strip is 35 m across), five cameras each.
  Eigen::Vector3d corner = Eigen::Vector3d::Constant(1e9);
  for (const auto& [id, pose] : scene.true_cam_from_world) {
    const Eigen::Vector3d c = CenterOf(pose);
    if (c.head<2>().sum() < corner.head<2>().sum()) corner = c;
  }
  std::set<int64_t> moved;
  const Eigen::Vector3d shift(0.6, -0.4, 0.3);
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(
      0.3 * M_PI / 180, Eigen::Vector3d(1, 2, 3).normalized()));
  for (auto& [id, image] : rec.images) {
    const Eigen::Vector3d c = CenterOf(scene.true_cam_from_world.at(id));
    if ((c - corner).head<2>().norm() > 25) continue;
    const Rigid3d world_from_cam = image.cam_from_world.Inverse();
    image.cam_from_world = Rigid3d{world_from_cam.rotation * turn,
                                   world_from_cam.translation + shift}
                               .Inverse();
    moved.insert(id);
  }
  ASSERT_EQ(moved.size(), 10u);  // two exposures of the five-camera rig
  const Reconstruction before = rec;

  const StrainedImagesResult r = AdjustStrainedImages({}, &rec);
  for (const int64_t id : moved) {
    EXPECT_TRUE(r.strained.count(id)) << rec.images.at(id).name;
  }
  EXPECT_LE(r.strained.size(), moved.size() + 5);
  EXPECT_GE(r.neighbours.size(), 5u);
  EXPECT_LT(r.ba.final_rmse_px, 0.75);

  // The reference: the same images adjusted from the truth, the rest held
  // (where the 0.5 px noise puts them: up to 0.11 m from the truth).
  Reconstruction reference = ModelAtTruth(scene, 3);
  BundleAdjustmentConfig config;
  config.variable_images = r.strained;
  config.variable_images.insert(r.neighbours.begin(), r.neighbours.end());
  BundleAdjust({}, config, &reference);
  for (const auto& [id, image] : rec.images) {
    const Rigid3d& want = reference.images.at(id).cam_from_world;
    const double error =
        (CenterOf(image.cam_from_world) - CenterOf(want)).norm();
    const double angle_deg =
        image.cam_from_world.rotation.angularDistance(want.rotation) * 180 /
        M_PI;
    const bool adjusted = config.variable_images.count(id);
    EXPECT_LT(error, 0.01) << image.name;
    EXPECT_LT(angle_deg, 0.005) << image.name;
    if (!adjusted) {  // held: as it was
      const Rigid3d& was = before.images.at(id).cam_from_world;
      EXPECT_EQ(was.translation, image.cam_from_world.translation);
      EXPECT_EQ(was.rotation.coeffs(), image.cam_from_world.rotation.coeffs());
    }
  }
}

TEST(StrainedImages, OptionsAreChecked) {
  StrainedImagesOptions o;
  o.rmse_ratio = 1.0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = {};
  o.min_shared_points = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = {};
  EXPECT_NO_THROW(o.Check());
}

}  // namespace
}  // namespace obsfm
