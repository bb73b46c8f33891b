#include "obsfm/sfm/global/global_mapper.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "obsfm/sfm/bundle_adjustment/self_calibration.h"
#include "obsfm/sfm/georeferencing/georeference.h"
#include "obsfm/testing/synthetic_scene.h"

namespace obsfm {
namespace {

struct Mapped {
  std::vector<Reconstruction> models;
  MapperSummary summary;
  GlobalMapperReport report;
};

Mapped MapGlobally(const MapperInput& input,
                   const GlobalMapperOptions& options = {}) {
  Mapped m;
  m.models = RunGlobalMapper(input, options, &m.summary, &m.report);
  for (const std::string& line : m.summary.log) {
    std::printf("  %s\n", line.c_str());
  }
  return m;
}

std::string Unregistered(const MapperSummary& summary) {
  std::string why;
  for (const auto& [name, reason] : summary.unregistered) {
    why += name + ": " + reason + "\n";
  }
  return why;
}

// Both mappers on one block, each model as the map stage finishes it
// (the incremental one fitted to the GNSS and adjusted with the priors):
// every image oriented by the global mapper, its poses at least as close
// to the truth as the incremental mapper's (`slack`, or within `tie` of
// the truth), its model already in the GNSS frame (no similarity: centres
// within a metre of the truth from 2 m priors), reprojection RMSE at the
// noise.
void CheckAgainstIncremental(const SyntheticScene& scene, bool focal_observable,
                             double slack,
                             const PoseErrors& tie = {0.001, 0.001}) {
  const size_t n = scene.input.scene.images.size();
  const Mapped global = MapGlobally(scene.input);
  ASSERT_EQ(global.models.size(), 1u) << Unregistered(global.summary);
  Reconstruction rec = global.models[0];
  EXPECT_EQ(rec.NumRegistered(), n) << Unregistered(global.summary);
  EXPECT_TRUE(global.report.rotations_from_priors);

  MapperSummary incremental_summary;
  std::vector<Reconstruction> incremental = RunIncrementalMapper(
      scene.input, IncrementalMapperOptions{}, &incremental_summary);
  ASSERT_FALSE(incremental.empty());
  // As the map stage finishes an incremental model: the similarity to the
  // GNSS, then an adjustment with the priors (the global mapper's are in
  // all of its adjustments).
  ASSERT_TRUE(GeoreferenceToPriors({}, &incremental[0]).ok);
  BundleAdjustmentOptions gnss_ba;
  gnss_ba.use_position_priors = true;
  BundleAdjustmentConfig config;
  for (const int64_t id : incremental[0].RegisteredImageIds()) {
    config.variable_images.insert(id);
  }
  config.refine_intrinsics = true;
  BundleAdjustWithSelfCalibration({}, gnss_ba, config, &incremental[0],
                                  &incremental_summary.calibration);
  const PoseErrors g = ErrorsAgainstTruth(rec, scene);
  const PoseErrors i = ErrorsAgainstTruth(incremental[0], scene);
  const PoseErrors absolute = ErrorsAgainstTruth(rec, scene, false);
  std::printf(
      "global: %zu images, %.4f m %.4f deg (in the GNSS frame %.3f m), "
      "%.1f s\nincremental: %zu images, %.4f m %.4f deg, %.1f s\n",
      rec.NumRegistered(), g.center_rmse_m, g.rotation_rmse_deg,
      absolute.center_rmse_m, global.summary.time_s,
      incremental[0].NumRegistered(), i.center_rmse_m, i.rotation_rmse_deg,
      incremental_summary.time_s);
  EXPECT_LE(g.center_rmse_m,
            std::max(slack * i.center_rmse_m, tie.center_rmse_m));
  EXPECT_LE(g.rotation_rmse_deg,
            std::max(slack * i.rotation_rmse_deg, tie.rotation_rmse_deg));
  EXPECT_LT(absolute.center_rmse_m, 1.0);
  const double rmse = rec.UpdateErrors();
  EXPECT_LT(rmse, 0.85);  // 0.707 px for sigma 0.5
  // A flat nadir block with GNSS of 2 m leaves focal length and height
  // trading off (both mappers stay near the prior, 2 % off).
  if (!focal_observable) return;
  for (const auto& [id, camera] : rec.cameras) {
    const CameraIntrinsics& truth = scene.true_cameras.at(id);
    EXPECT_NEAR(camera.intrinsics.focal_px, truth.focal_px,
                0.005 * truth.focal_px)
        << "camera " << id;
  }
}

// A five-camera oblique rig, 10 % wrong matches in every
// pair, 2 m GNSS noise, 2 deg attitude noise.
// Each image's three strongest pairs (about MST-Expansion's density; every
// pair would make the sanitized build's run of this test minutes long).
TEST(GlobalMapper, ObliqueBlockAsAccurateAsIncremental) {
  SyntheticSceneOptions options;
  options.pairs_per_image = 3;
  CheckAgainstIncremental(MakeSyntheticScene(options), true, 1.1);
}

// A nadir-only block of strips x exposures, each image's three strongest
// pairs.
SyntheticSceneOptions SparseNadirBlock(int strips, int exposures) {
  SyntheticSceneOptions options;
  options.oblique_rig = false;
  options.strips = strips;
  options.exposures_per_strip = exposures;
  options.along_spacing_m = 15;
  options.across_spacing_m = 25;
  options.pairs_per_image = 3;
  return options;
}

// Nadir only and sparse: each image's three strongest pairs (two leave
// the strips apart). The flat nadir block leaves tilt, focal length and
// height trading off, and each mapper settles in one of two solutions by
// the build's rounding: about 0.05 m and 0.055 deg, or 0.075 m and 0.15 to
// 0.19 deg from the truth, and GCC and Clang builds land the two mappers in
// different ones. Either is a tie: the global
// mapper within 30 % of the incremental one or in the worse of the two.
TEST(GlobalMapper, SparseNadirBlockAsAccurateAsIncremental) {
  CheckAgainstIncremental(MakeSyntheticScene(SparseNadirBlock(4, 12)), false,
                          1.3, {0.085, 0.2});
}

// Without attitude priors the spanning tree starts the rotations and the
// relative translations turn them into the GNSS frame, where the GNSS
// centres seed the positions as before.
TEST(GlobalMapper, WithoutAttitudePriors) {
  SyntheticSceneOptions options;
  options.pairs_per_image = 3;
  SyntheticScene scene = MakeSyntheticScene(options);
  for (auto& [id, image] : scene.input.scene.images) {
    image.prior_rotation.reset();
  }
  const Mapped global = MapGlobally(scene.input);
  ASSERT_EQ(global.models.size(), 1u);
  EXPECT_FALSE(global.report.rotations_from_priors);
  EXPECT_GT(global.report.frame_pairs, 50u);
  EXPECT_EQ(global.models[0].NumRegistered(), 90u)
      << Unregistered(global.summary);
  const PoseErrors e = ErrorsAgainstTruth(global.models[0], scene);
  const PoseErrors absolute =
      ErrorsAgainstTruth(global.models[0], scene, false);
  std::printf(
      "without attitude priors: %.4f m %.4f deg, %.3f m in the GNSS "
      "frame\n",
      e.center_rmse_m, e.rotation_rmse_deg, absolute.center_rmse_m);
  EXPECT_LT(e.center_rmse_m, 0.26);
  EXPECT_LT(e.rotation_rmse_deg, 3 * 0.5 / 800 * 180 / M_PI);
  EXPECT_LT(absolute.center_rmse_m, 1.0);
}

// The Brighton block's flight: one strip's attitude priors turned 180 deg
// about the (nadir) optical axis, as its gimbal yaw was. Without the check
// their relative rotations to the other strips were all dropped and the
// strip re-posed by P3P (Brighton: 1.13 px); with it those priors are
// listed and unused, and the block comes out as with good priors.
TEST(GlobalMapper, AStripsAttitudePriorsHalfwayRoundAreNotUsed) {
  SyntheticScene scene = MakeSyntheticScene(SparseNadirBlock(3, 10));
  const Mapped good = MapGlobally(scene.input);
  const Eigen::Quaterniond flip(
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));
  std::set<std::string> flipped;
  for (auto& [id, image] : scene.input.scene.images) {
    if (image.name.rfind("s1_", 0) != 0) continue;
    image.prior_rotation = flip * *image.prior_rotation;
    flipped.insert(image.name);
  }
  ASSERT_EQ(flipped.size(), 10u);
  const Mapped bad = MapGlobally(scene.input);
  std::set<std::string> rejected;
  for (const auto& [name, deg] : bad.report.rejected_attitude_priors) {
    rejected.insert(name);
    EXPECT_NEAR(deg, 180, 10) << name;
  }
  EXPECT_EQ(rejected, flipped);
  EXPECT_TRUE(good.report.rejected_attitude_priors.empty());
  ASSERT_EQ(bad.models.size(), 1u) << Unregistered(bad.summary);
  EXPECT_EQ(bad.models[0].NumRegistered(), 30u) << Unregistered(bad.summary);
  EXPECT_EQ(bad.report.dropped_pairs.size(), good.report.dropped_pairs.size());
  const PoseErrors g = ErrorsAgainstTruth(good.models[0], scene);
  const PoseErrors b = ErrorsAgainstTruth(bad.models[0], scene);
  std::printf("good priors %.4f m %.4f deg, a strip's turned %.4f m %.4f deg\n",
              g.center_rmse_m, g.rotation_rmse_deg, b.center_rmse_m,
              b.rotation_rmse_deg);
  EXPECT_LE(b.center_rmse_m, 1.2 * g.center_rmse_m + 0.002);
  EXPECT_LE(b.rotation_rmse_deg, 1.2 * g.rotation_rmse_deg + 0.002);
}

// A 30-image block whose GNSS priors `spoil` makes unusable: no model,
// every image reported with a reason that says `why` (the map stage maps
// such a block incrementally).
void CheckEveryImageReported(void (*spoil)(SfmImage*), const std::string& why) {
  SyntheticSceneOptions options;
  options.strips = 2;
  options.exposures_per_strip = 3;
  SyntheticScene scene = MakeSyntheticScene(options);
  for (auto& [id, image] : scene.input.scene.images) spoil(&image);
  const Mapped global = MapGlobally(scene.input);
  EXPECT_TRUE(global.models.empty());
  ASSERT_EQ(global.summary.unregistered.size(), 30u);
  const std::string& reason = global.summary.unregistered.begin()->second;
  EXPECT_NE(reason.find(why), std::string::npos) << reason;
}

// Without GNSS the global mapper cannot position.
TEST(GlobalMapper, WithoutGnssEveryImageIsReported) {
  CheckEveryImageReported([](SfmImage* image) { image->prior_center.reset(); },
                          "0 GNSS priors (3 needed)");
}

// GNSS priors at one position (a receiver without a fix) fix no scale.
TEST(GlobalMapper, GnssPriorsAtOnePositionAreReported) {
  CheckEveryImageReported(
      [](SfmImage* image) { image->prior_center = Eigen::Vector3d(1, 2, 3); },
      "fix no scale");
}

// One strip (a corridor): the rig's cameras share a position, the GNSS
// priors lie on a line and fix no turn about it. As the map stage
// finishes them, both mappers' models come within a degree of the true
// rotations in the GNSS frame (no similarity to the truth): the turn from
// the attitude priors (1 deg noise). Without it the incremental model was
// 73 deg off, the global one 2.4 deg (150-image strip).
TEST(GlobalMapper, ACorridorIsTurnedAboutItsLineByTheAttitudePriors) {
  SyntheticSceneOptions options;
  options.strips = 1;
  options.exposures_per_strip = 10;
  options.attitude_sigma_deg = 1.0;
  options.pairs_per_image = 4;
  const SyntheticScene scene = MakeSyntheticScene(options);
  const Mapped global = MapGlobally(scene.input);
  ASSERT_EQ(global.models.size(), 1u) << Unregistered(global.summary);
  Reconstruction rec = global.models[0];
  GeoreferenceResult turned;
  ResolveRollAboutPriorLine({}, &rec, &turned);
  EXPECT_EQ(turned.roll_from, "attitude priors (50)");

  std::vector<Reconstruction> incremental =
      RunIncrementalMapper(scene.input, IncrementalMapperOptions{}, nullptr);
  ASSERT_FALSE(incremental.empty());
  const GeoreferenceResult fit = GeoreferenceToPriors({}, &incremental[0]);
  ASSERT_TRUE(fit.ok);
  EXPECT_EQ(fit.roll_from.rfind("attitude priors", 0), 0u) << fit.roll_from;
  const PoseErrors g = ErrorsAgainstTruth(rec, scene, false);
  const PoseErrors i = ErrorsAgainstTruth(incremental[0], scene, false);
  std::printf(
      "in the GNSS frame: global %.3f deg (turned %.2f deg), "
      "incremental %.3f deg (turned %.2f deg)\n",
      g.rotation_rmse_deg, turned.roll_deg, i.rotation_rmse_deg, fit.roll_deg);
  EXPECT_LT(g.rotation_rmse_deg, 1.0);
  EXPECT_LT(i.rotation_rmse_deg, 1.0);
  // Against the truth after a similarity (its turn about the line from the
  // rotations): as accurate as the incremental mapper.
  EXPECT_LE(ErrorsAgainstTruth(rec, scene).rotation_rmse_deg,
            1.2 * ErrorsAgainstTruth(incremental[0], scene).rotation_rmse_deg +
                0.005);
}

// A pair whose matches are shifted by one (every one wrong, still
// "verified") gives no relative pose or one the averaging drops; an image
// without pairs is reported.
TEST(GlobalMapper, WrongPairsAndLonelyImagesAreReported) {
  SyntheticSceneOptions options;
  options.strips = 2;
  options.exposures_per_strip = 5;
  SyntheticScene scene = MakeSyntheticScene(options);
  FeatureMatches& wrong = scene.input.pairs[3].inlier_matches;
  ASSERT_GT(wrong.size(), 40u);
  const uint32_t first = wrong[0].idx2;
  for (size_t k = 0; k + 1 < wrong.size(); ++k)
    wrong[k].idx2 = wrong[k + 1].idx2;
  wrong.back().idx2 = first;
  AddImageWithoutPairs(&scene, 999, "lonely.jpg");
  const Mapped global = MapGlobally(scene.input);
  ASSERT_EQ(global.models.size(), 1u);
  EXPECT_EQ(global.models[0].NumRegistered(), 50u)
      << Unregistered(global.summary);
  ASSERT_TRUE(global.summary.unregistered.count("lonely.jpg"));
  EXPECT_EQ(global.summary.unregistered.at("lonely.jpg"), "no verified pair");
  // The shifted pair: no pose, or one dropped.
  EXPECT_TRUE(global.report.relative_poses < global.report.pairs ||
              !global.report.dropped_pairs.empty());
}

TEST(GlobalMapper, OptionsAreChecked) {
  GlobalMapperOptions o;
  o.ba_rounds = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = {};
  o.positioning.max_tracks_per_image = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace obsfm
