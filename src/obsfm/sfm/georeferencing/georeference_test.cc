#include "obsfm/sfm/georeferencing/georeference.h"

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
  EXPECT_TRUE(fit.roll_from.empty());  // a grid fixes every turn
}

// A model in a frame of its own: half scale, turned 1.1 rad about a
// skew axis, shifted.
Sim3d SomeModelFromWorld() {
  Sim3d sim;
  sim.scale = 0.5;
  sim.rotation = Eigen::Quaterniond(
      Eigen::AngleAxisd(1.1, Eigen::Vector3d(-2, 1, 3).normalized()));
  sim.translation = Eigen::Vector3d(5, -3, 8);
  return sim;
}

// Every prior at one position (a receiver without a fix): no scale to fit,
// the model left as it was.
TEST(Georeference, PriorsAtOnePositionAreNotFitted) {
  Reconstruction rec = GridWithOneFarImage();
  for (auto& [id, image] : rec.images) {
    image.prior_center = Eigen::Vector3d(10, 20, 100);
  }
  rec.Transform(SomeModelFromWorld());
  const Eigen::Vector3d before = rec.images.at(1).Center();
  const GeoreferenceResult fit = GeoreferenceToPriors({}, &rec);
  EXPECT_FALSE(fit.ok);
  EXPECT_NE(fit.failure.find("fix no scale"), std::string::npos) << fit.failure;
  EXPECT_NEAR((rec.images.at(1).Center() - before).norm(), 0.0, 1e-12);
}

// A prior at 1e200 m (its squares overflow) is an outlier of the fit, not
// a reason to refuse the others.
TEST(Georeference, AnAbsurdPriorIsAnOutlier) {
  Reconstruction rec = GridWithOneFarImage();
  rec.images.at(5).prior_center = Eigen::Vector3d(1e200, 0, 0);
  std::vector<const SfmImage*> images;
  for (const auto& [id, image] : rec.images) images.push_back(&image);
  EXPECT_EQ(WhyPriorsFixNoScale(images, 1.0), "");
  rec.Transform(SomeModelFromWorld());
  const GeoreferenceResult fit = GeoreferenceToPriors({}, &rec);
  ASSERT_TRUE(fit.ok) << fit.failure;
  EXPECT_EQ(fit.inliers, 7u);
  ASSERT_EQ(fit.outliers.size(), 1u);
  EXPECT_EQ(fit.outliers[0].first, "far.jpg");
}

// One strip of a three-camera rig (nadir and 30 deg to either side) along
// x = y, 30 exposures 10 m apart, the cameras of an exposure at one
// centre; GNSS priors 1 m off (sigma 1 m), so across the strip they show
// only noise.
struct Corridor {
  Reconstruction truth;
  std::vector<Eigen::Vector3d> noise;
};

Corridor MakeCorridor() {
  Corridor c;
  const Eigen::Vector3d along = Eigen::Vector3d(1, 1, 0).normalized();
  const Eigen::Quaterniond nadir(
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));  // looks down
  int64_t id = 1;
  for (int e = 0; e < 30; ++e) {
    const Eigen::Vector3d center =
        Eigen::Vector3d(100, 50, 120) + 10.0 * e * along;
    // Deterministic noise of about 1 m, a different turn each exposure.
    const Eigen::Vector3d noise(std::sin(1.3 * e), std::cos(2.1 * e),
                                std::sin(0.7 * e + 1));
    for (const double side_deg : {-30.0, 0.0, 30.0}) {
      SfmImage image;
      image.image_id = id;
      image.name = std::to_string(id);
      image.registered = true;
      image.prior_sigma = Eigen::Vector3d::Ones();
      image.prior_center = center + noise;
      // Turned about the strip: the obliques look to either side.
      const Eigen::Quaterniond cam_from_world =
          Eigen::Quaterniond(Eigen::AngleAxisd(side_deg * M_PI / 180,
                                               Eigen::Vector3d::UnitY())) *
          nadir *
          Eigen::Quaterniond(
              Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()))
              .conjugate();
      image.cam_from_world.rotation = cam_from_world;
      image.cam_from_world.translation = -(cam_from_world * center);
      c.truth.images[id] = image;
      ++id;
    }
  }
  return c;
}

// The largest angle between a model's camera rotations and the truth's.
double MaxRotationErrorDeg(const Reconstruction& rec,
                           const Reconstruction& truth) {
  double worst = 0;
  for (const auto& [id, image] : truth.images) {
    const Eigen::Quaterniond d = rec.images.at(id).cam_from_world.rotation *
                                 image.cam_from_world.rotation.conjugate();
    worst = std::max(worst, Eigen::AngleAxisd(d).angle() * 180 / M_PI);
  }
  return worst;
}

// `rec` (the truth with its priors) put in a frame of its own, then fitted
// to its priors: the turn about the line from `from`, every camera within
// 0.3 deg of the truth.
void CheckCorridorFit(Reconstruction rec, const Reconstruction& truth,
                      const std::string& from) {
  rec.Transform(SomeModelFromWorld());
  const GeoreferenceResult fit = GeoreferenceToPriors({}, &rec);
  ASSERT_TRUE(fit.ok);
  EXPECT_EQ(fit.roll_from, from);
  EXPECT_LT(MaxRotationErrorDeg(rec, truth), 0.3);
}

// The turn about the strip comes from the attitude priors (0.5 deg noise,
// two of them half way round: the median ignores them); the centres
// alone leave it to the noise.
TEST(Georeference, ACorridorsTurnAboutItsLineComesFromTheAttitudePriors) {
  const Corridor c = MakeCorridor();
  Reconstruction rec = c.truth;
  for (auto& [id, image] : rec.images) {
    const Eigen::Vector3d axis(std::sin(id), std::cos(3.0 * id), 1);
    image.prior_rotation = Eigen::Quaterniond(Eigen::AngleAxisd(
                               0.5 * M_PI / 180, axis.normalized())) *
                           image.cam_from_world.rotation;
  }
  rec.images.at(4).prior_rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ())) *
      *rec.images.at(4).prior_rotation;
  rec.images.at(40).prior_rotation = rec.images.at(4).prior_rotation;
  CheckCorridorFit(rec, c.truth, "attitude priors (90)");
}

// Without attitude priors the cameras look down on average (the rig's
// obliques to either side of the nadir camera).
TEST(Georeference, ACorridorWithoutAttitudePriorsIsTurnedToLookDown) {
  const Corridor c = MakeCorridor();
  CheckCorridorFit(c.truth, c.truth, "cameras looking down");
}

// A model in the priors' frame turned about the strip (as adjustments
// with position priors alone may leave it) is turned back; one off a line
// is left alone.
TEST(Georeference, ResolveRollTurnsAModelInThePriorsFrameBack) {
  const Corridor c = MakeCorridor();
  Reconstruction rec = c.truth;
  for (auto& [id, image] : rec.images) {
    image.prior_rotation = image.cam_from_world.rotation;
  }
  rec.Transform(TurnAboutLine(Eigen::Vector3d(1, 1, 0).normalized(), 0.05,
                              rec.images.at(1).Center()));
  GeoreferenceResult result;
  ResolveRollAboutPriorLine({}, &rec, &result);
  // The line's direction from the noisy priors: a thousandth of a degree.
  EXPECT_NEAR(result.roll_deg, -0.05 * 180 / M_PI, 0.01);
  EXPECT_LT(MaxRotationErrorDeg(rec, c.truth), 0.01);

  Reconstruction grid = GridWithOneFarImage();
  GeoreferenceResult none;
  ResolveRollAboutPriorLine({}, &grid, &none);
  EXPECT_TRUE(none.roll_from.empty());
}

// Hand-made: a turn of 0.4 rad about z after a similarity of 0.2 rad
// about x, seen by two cameras.
TEST(Georeference, TwistTowardsRotationsFindsTheTurnAboutTheAxis) {
  const Eigen::Quaterniond sim(
      Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond twist(
      Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
  std::vector<Eigen::Quaterniond> model, target;
  for (const double a : {0.3, -1.2}) {
    const Eigen::Quaterniond cam_from_target(
        Eigen::AngleAxisd(a, Eigen::Vector3d(1, 2, 3).normalized()));
    target.push_back(cam_from_target);
    // cam_from_model = cam_from_target * target_from_model.
    model.push_back(cam_from_target * twist * sim);
  }
  EXPECT_NEAR(
      TwistTowardsRotations(sim, Eigen::Vector3d::UnitZ(), model, target), 0.4,
      1e-12);
}

}  // namespace
}  // namespace obsfm
