#include "obsfm/sfm/georeference.h"

#include <gtest/gtest.h>

#include <cmath>

namespace obsfm {
namespace {

// Eight registered images on a 3 x 3 grid (one corner missing), 1 m
// sigmas, their centres on their priors except "far.jpg", 40 m off.
Reconstruction GridWithOneFarImage() {
  Reconstruction rec;
  int64_t id = 1;
  for (int x = 0; x < 3; ++x) {
    for (int y = 0; y < 3; ++y) {
      if (x == 2 && y == 2) continue;
      SfmImage image;
      image.image_id = id;
      image.name = std::to_string(id);
      if (id == 5) image.name = "far.jpg";
      image.registered = true;
      image.prior_sigma = Eigen::Vector3d::Ones();
      const Eigen::Vector3d center(30.0 * x, 30.0 * y + 2 * x, 100.0 + x);
      image.prior_center = center;
      const Eigen::Vector3d placed =
          id == 5 ? center + Eigen::Vector3d(0, 40, 0) : center;
      image.cam_from_world.translation = -placed;  // identity rotation
      rec.images[id] = image;
      ++id;
    }
  }
  return rec;
}

TEST(Georeference, FitToPriorsListsTheImageFarFromItsPrior) {
  const GeoreferenceResult fit = FitToPriors({}, GridWithOneFarImage());
  EXPECT_TRUE(fit.ok);
  EXPECT_EQ(fit.images_with_priors, 8u);
  EXPECT_EQ(fit.inliers, 7u);
  ASSERT_EQ(fit.outliers.size(), 1u);
  EXPECT_EQ(fit.outliers[0].first, "far.jpg");
  EXPECT_NEAR(fit.outliers[0].second, 40.0, 1e-9);
  EXPECT_NEAR(fit.rmse_m, 0.0, 1e-9);
}

// The model in a frame of its own (half scale, turned, shifted): the
// similarity to the priors takes the seven, and the eighth is listed at
// its distance after it.
TEST(Georeference, TheSimilarityListsTheImageFarFromItsPrior) {
  Reconstruction rec = GridWithOneFarImage();
  Sim3d model_from_world;
  model_from_world.scale = 0.5;
  model_from_world.rotation = Eigen::Quaterniond(
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  model_from_world.translation = Eigen::Vector3d(5, -3, 8);
  rec.Transform(model_from_world);
  const GeoreferenceResult fit = GeoreferenceToPriors({}, &rec);
  ASSERT_TRUE(fit.ok);
  EXPECT_EQ(fit.inliers, 7u);
  ASSERT_EQ(fit.outliers.size(), 1u);
  EXPECT_EQ(fit.outliers[0].first, "far.jpg");
  EXPECT_NEAR(fit.outliers[0].second, 40.0, 1e-6);
  EXPECT_NEAR(fit.world_from_model.scale, 2.0, 1e-9);
}

}  // namespace
}  // namespace obsfm
