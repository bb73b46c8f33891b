#include "obsfm/sfm/bundle_adjustment/self_calibration.h"

#include <gtest/gtest.h>

#include "obsfm/testing/synthetic_scene.h"

namespace obsfm {
namespace {

using Status = CameraCalibrationState::Status;

CameraIntrinsics Camera(int width, int height, double focal) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.focal_px = focal;
  k.cx = width / 2.0;
  k.cy = height / 2.0;
  return k;
}

// Hand-computed: 1000 x 750 at f 800 has its corner at r = 625 / 800 =
// 0.78125 (r^2 = 0.6104); with k1 alone d(r_d)/dr = 1 + 3 k1 r^2 is 0.084
// there for k1 = -0.5 and -0.099 for k1 = -0.6.
TEST(SelfCalibration, RadialDistortionMustNotFoldBeforeTheCorner) {
  CameraIntrinsics k = Camera(1000, 750, 800);
  k.k1 = -0.5;
  EXPECT_TRUE(RadialDistortionIsMonotonic(k));
  k.k1 = -0.6;
  EXPECT_FALSE(RadialDistortionIsMonotonic(k));
  // A factory lens (1200 x 900, f 935): 1 + 3 k1 r^2 + 5 k2 r^4 +
  // 7 k3 r^6 = 1.11 at the corner; monotonic.
  CameraIntrinsics factory = Camera(1200, 900, 935);
  factory.k1 = 0.178;
  factory.k2 = -0.475;
  factory.k3 = 0.402;
  EXPECT_TRUE(RadialDistortionIsMonotonic(factory));
}

TEST(SelfCalibration, ARunawayWithAMonotonicCurveIsCaughtByTheFocalBound) {
  SfmCamera camera;
  camera.prior = Camera(1200, 900, 935);
  camera.focal_known = true;
  camera.intrinsics = camera.prior;
  EXPECT_EQ(ImplausibleIntrinsics(camera, 0.1, true), "");
  // A runaway seen on a real block: f 2134, k1 1.67, k2 -7.8 (k3 held at
  // 0.402). Its distortion is still monotonic out to the corner (r = 0.351:
  // 1.03), so only the focal bound catches it.
  camera.intrinsics.focal_px = 2134;
  camera.intrinsics.k1 = 1.67;
  camera.intrinsics.k2 = -7.8;
  camera.intrinsics.k3 = 0.402;
  EXPECT_TRUE(RadialDistortionIsMonotonic(camera.intrinsics));
  const std::string why = ImplausibleIntrinsics(camera, 0.1, true);
  EXPECT_NE(why.find("focal 2134.0 px is +128.2 % from the prior 935.0 px"),
            std::string::npos)
      << why;
  EXPECT_EQ(ImplausibleIntrinsics(camera, 0.1, false), "");
  // Unknown focal (no rig file, no EXIF): no bound.
  camera.focal_known = false;
  EXPECT_EQ(ImplausibleIntrinsics(camera, 0.1, true), "");
  camera.intrinsics.cx = -3;
  EXPECT_NE(ImplausibleIntrinsics(camera, 0.1, true).find("principal point"),
            std::string::npos);
}

// A five-camera oblique block of testing/synthetic_scene (40 images; f
// 800, k1 -0.05, k2 0.01: the obliques see the relief that makes the focal
// length observable) at its true poses and intrinsics, its tracks
// triangulated; each camera's prior is the truth with the focal length
// `prior_error` off and, when `distortion_known`, the true distortion.
struct TrueModel {
  SyntheticScene scene;
  Reconstruction rec;
  BundleAdjustmentConfig config;
};

SyntheticSceneOptions TwoStripOptions() {
  SyntheticSceneOptions o;
  o.strips = 2;
  o.exposures_per_strip = 4;
  o.num_points = 2000;
  o.outlier_ratio = 0;
  return o;
}

TrueModel MakeTrueModel(double prior_error, bool distortion_known,
                        const SyntheticSceneOptions& o = TwoStripOptions()) {
  TrueModel m{MakeSyntheticScene(o), {}, {}};
  m.rec = ModelAtTruth(m.scene);
  for (auto& [id, camera] : m.rec.cameras) {
    camera.prior = camera.intrinsics;
    camera.prior.focal_px *= 1 + prior_error;
    if (!distortion_known) camera.prior.k1 = camera.prior.k2 = 0;
    camera.distortion_known = distortion_known;
  }
  for (const auto& [id, image] : m.rec.images) {
    m.config.variable_images.insert(id);
  }
  m.config.refine_intrinsics = true;
  m.config.gauge_image1 = *m.config.variable_images.begin();
  m.config.gauge_image2 = *std::next(m.config.variable_images.begin());
  return m;
}

BundleAdjustmentSummary Adjust(const SelfCalibrationOptions& calibration,
                               TrueModel* m, SelfCalibrationState* state) {
  BundleAdjustmentOptions ba;
  ba.max_num_iterations = 30;
  return BundleAdjustWithSelfCalibration(calibration, ba, m->config, &m->rec,
                                         state);
}

// Focal priors 20 % off that the data contradict: holding them costs
// several times the RMSE, so the refined focal lengths are kept (at the
// truth) and the disagreement reported.
TEST(SelfCalibration, AWrongPriorDoesNotPullTheModelAway) {
  TrueModel m = MakeTrueModel(0.2, false);
  SelfCalibrationState state;
  Adjust(SelfCalibrationOptions{}, &m, &state);
  ASSERT_EQ(state.events.size(), m.rec.cameras.size());
  EXPECT_NE(state.events[0].find("the prior is wrong"), std::string::npos)
      << state.events[0];
  for (const auto& [id, camera] : m.rec.cameras) {
    EXPECT_NEAR(camera.intrinsics.focal_px, 800, 0.005 * 800) << id;
    EXPECT_EQ(state.cameras.at(id).status, Status::kPriorRejected) << id;
  }
}

// Focal priors 1.5x the truth: the data would reject them, but the truth is
// 33 % from the prior, past the 30 % that any data may move a focal length
// (the runaway of a block going wrong passes the RMSE test too): held at
// the prior. Allowed 50 %, the data win.
TEST(SelfCalibration, NoDataMoveAFocalPastTheHardBound) {
  TrueModel m = MakeTrueModel(0.5, false);
  SelfCalibrationState state;
  Adjust(SelfCalibrationOptions{}, &m, &state);
  ASSERT_EQ(state.events.size(), m.rec.cameras.size());
  for (const auto& [id, camera] : m.rec.cameras) {
    EXPECT_DOUBLE_EQ(camera.intrinsics.focal_px, camera.prior.focal_px) << id;
    const CameraCalibrationState& s = state.cameras.at(id);
    EXPECT_EQ(s.status, Status::kFocalHeld) << id;
    // What the data wanted: the true focal length, at a lower RMSE.
    EXPECT_NEAR(s.wanted_focal_px, 800, 0.01 * 800) << id;
    EXPECT_GT(s.rmse_held_px, 2 * s.rmse_refined_px) << id;
  }
  EXPECT_EQ(state.events[0].find("the prior is wrong"), std::string::npos)
      << state.events[0];

  TrueModel wide = MakeTrueModel(0.5, false);
  SelfCalibrationOptions calibration;
  calibration.max_focal_change_rejected = 0.5;
  SelfCalibrationState wide_state;
  Adjust(calibration, &wide, &wide_state);
  for (const auto& [id, camera] : wide.rec.cameras) {
    EXPECT_NEAR(camera.intrinsics.focal_px, 800, 0.005 * 800) << id;
    EXPECT_EQ(wide_state.cameras.at(id).status, Status::kPriorRejected) << id;
  }
}

// When holding costs nothing (tolerance unbounded) a focal length that
// leaves its bound is held at its prior; without a known distortion the
// distortion goes on being refined, with one the whole prior is held.
TEST(SelfCalibration, AFocalLeavingItsBoundIsHeldAtThePrior) {
  SelfCalibrationOptions calibration;
  calibration.held_rmse_tolerance = 1e9;
  for (const bool distortion_known : {false, true}) {
    TrueModel m = MakeTrueModel(0.2, distortion_known);
    SelfCalibrationState state;
    Adjust(calibration, &m, &state);
    ASSERT_EQ(state.events.size(), m.rec.cameras.size());
    for (const auto& [id, camera] : m.rec.cameras) {
      EXPECT_DOUBLE_EQ(camera.intrinsics.focal_px, camera.prior.focal_px);
      if (distortion_known) {
        EXPECT_EQ(state.cameras.at(id).status, Status::kHeld);
        EXPECT_EQ(camera.intrinsics.k1, camera.prior.k1);
        EXPECT_EQ(camera.intrinsics.k2, camera.prior.k2);
      } else {
        EXPECT_EQ(state.cameras.at(id).status, Status::kFocalHeld);
        EXPECT_NE(camera.intrinsics.k1, m.scene.true_cameras.at(id).k1);
      }
    }
    // A held camera stays held: the next adjustment leaves it alone.
    const double focal = m.rec.cameras.at(1).intrinsics.focal_px;
    Adjust(calibration, &m, &state);
    EXPECT_EQ(m.rec.cameras.at(1).intrinsics.focal_px, focal);
    EXPECT_EQ(state.events.size(), m.rec.cameras.size());
  }
}

// Within the bound the refined focal length is accepted; a camera with too
// few images is not refined at all.
TEST(SelfCalibration, RefinesOnlyConstrainedCamerasWithinTheBound) {
  TrueModel m = MakeTrueModel(0.05, false);
  for (auto& [id, camera] : m.rec.cameras) camera.intrinsics = camera.prior;
  SelfCalibrationState state;
  SelfCalibrationOptions calibration;
  calibration.min_observations = 0;
  calibration.min_images = 9;  // each camera has 8
  Adjust(calibration, &m, &state);
  for (const auto& [id, camera] : m.rec.cameras) {
    EXPECT_EQ(state.cameras.at(id).status, Status::kNotRefined);
    EXPECT_EQ(camera.intrinsics.focal_px, camera.prior.focal_px);
  }
  calibration.min_images = 8;
  Adjust(calibration, &m, &state);
  EXPECT_TRUE(state.events.empty());
  for (const auto& [id, camera] : m.rec.cameras) {
    EXPECT_EQ(state.cameras.at(id).status, Status::kRefined);
    EXPECT_NEAR(camera.intrinsics.focal_px, 800, 0.005 * 800) << id;
  }
}

// One strip of nadir images: translations only, every optical axis the
// same, where the focal length cannot be observed. It stays at its prior
// (5 % off) while the distortion is refined; without the view-spread rule
// the adjustment moves it (here only a little: the poses start true, and
// the focal prior holds an unobservable focal length near itself).
TEST(SelfCalibration, NoFocalRefinedFromViewsAlongOneAxis) {
  SyntheticSceneOptions o = TwoStripOptions();
  o.strips = 1;
  o.exposures_per_strip = 8;
  o.oblique_rig = false;
  SelfCalibrationOptions calibration;
  calibration.min_observations = 0;
  for (const double spread : {5.0, 0.0}) {
    calibration.min_focal_view_spread_deg = spread;
    TrueModel m = MakeTrueModel(0.05, false, o);
    for (auto& [id, camera] : m.rec.cameras) camera.intrinsics = camera.prior;
    SelfCalibrationState state;
    Adjust(calibration, &m, &state);
    const SfmCamera& camera = m.rec.cameras.at(1);
    EXPECT_NE(camera.intrinsics.k1, 0) << spread;
    if (spread > 0) {
      EXPECT_EQ(camera.intrinsics.focal_px, camera.prior.focal_px);
    } else {
      EXPECT_NE(camera.intrinsics.focal_px, camera.prior.focal_px);
    }
  }
}

}  // namespace
}  // namespace obsfm
