// Bundle adjustment of rolling-shutter images against a hand-built truth:
// nadir images along a line over rolling ground, each row of each image
// seen from the pose at its time (rolling_shutter.h), 0.3 px noise.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "obsfm/sfm/bundle_adjustment/bundle_adjustment.h"

namespace obsfm {
namespace {

constexpr double kReadout = 0.045, kSpeed = 14.0, kHeight = 60.0;
constexpr int kImages = 12;

struct Truth {
  Reconstruction model;  // the true poses, points and motions
  std::map<int64_t, Eigen::Vector3d> centers;
};

CameraIntrinsics Camera() {
  CameraIntrinsics k;
  k.width = 1000;
  k.height = 750;
  k.focal_px = 800;
  k.cx = 500;
  k.cy = 375;
  k.k1 = -0.08;
  return k;
}

// Two strips 30 m apart flown in opposite directions (one strip alone
// cannot tell its shear from a sheared ground), images 12 m apart, each
// heading along its strip and turning a little; ground points with +-6 m of
// relief.
Truth MakeTruth(std::mt19937& rng) {
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> uniform(-1, 1);
  Truth truth;
  Reconstruction& rec = truth.model;
  SfmCamera camera;
  camera.camera_id = 1;
  camera.intrinsics = camera.prior = Camera();
  camera.readout_s = kReadout;
  rec.cameras[1] = camera;
  // Nadir, image x along the flight: camera x = world x, y = -world y,
  // z down; the way back turned half a circle about the vertical.
  const Eigen::Matrix3d nadir =
      (Eigen::Matrix3d() << 1, 0, 0, 0, -1, 0, 0, 0, -1).finished();
  for (int i = 0; i < kImages; ++i) {
    const int strip = i < kImages / 2 ? 0 : 1;
    const int along = strip == 0 ? i : kImages - 1 - i;
    SfmImage image;
    image.image_id = i + 1;
    image.name = "image" + std::to_string(i + 1);
    image.camera_id = 1;
    image.registered = true;
    const Eigen::Vector3d center(12.0 * along, 30.0 * strip + 2 * uniform(rng),
                                 kHeight + uniform(rng));
    const Eigen::Matrix3d heading = strip == 0
                                        ? Eigen::Matrix3d::Identity()
                                        : Eigen::Matrix3d(Eigen::AngleAxisd(
                                              M_PI, Eigen::Vector3d::UnitZ()));
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(0.03 * normal(rng), Eigen::Vector3d::UnitX()) *
        Eigen::AngleAxisd(0.03 * normal(rng), Eigen::Vector3d::UnitY()) *
        nadir * heading.transpose();
    image.cam_from_world = {Eigen::Quaterniond(R), -(R * center)};
    const Eigen::Vector3d velocity(strip == 0 ? kSpeed : -kSpeed, 0, 0);
    const Eigen::Vector3d linear = R * velocity;
    const Eigen::Vector3d angular =
        0.08 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    image.motion = {angular.x(), angular.y(), angular.z(),
                    linear.x(),  linear.y(),  linear.z()};
    image.prior_center = center;
    image.prior_sigma = Eigen::Vector3d::Constant(0.05);
    truth.centers[image.image_id] = center;
    rec.images[image.image_id] = image;
  }
  const CameraIntrinsics k = Camera();
  for (int p = 0; p < 2500; ++p) {
    const Eigen::Vector3d X(-25 + 110 * (uniform(rng) + 1) / 2,
                            15 + 40 * uniform(rng), 6 * uniform(rng));
    std::vector<TrackElement> track;
    for (auto& [id, image] : rec.images) {
      Eigen::Vector2d pixel;
      if (!ProjectRollingShutterPixel(k, image.cam_from_world * X, image.motion,
                                      kReadout, &pixel) ||
          pixel.x() < 0 || pixel.y() < 0 || pixel.x() > k.width ||
          pixel.y() > k.height) {
        continue;
      }
      image.points2D.push_back(pixel +
                               0.3 * Eigen::Vector2d(normal(rng), normal(rng)));
      image.point3D_ids.push_back(-1);
      track.push_back({id, static_cast<uint32_t>(image.points2D.size() - 1)});
    }
    if (track.size() >= 2) rec.AddPoint(X, track);
  }
  return truth;
}

// The truth with its poses and points disturbed and the motions zeroed, as
// a mapper would hand it over; readout 0 models a global shutter.
Reconstruction Start(const Truth& truth, double readout, std::mt19937& rng) {
  std::normal_distribution<double> normal(0, 1);
  Reconstruction rec = truth.model;
  rec.cameras.at(1).readout_s = readout;
  for (auto& [id, image] : rec.images) {
    image.motion = {};
    const Eigen::Vector3d center =
        image.Center() +
        0.3 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    image.cam_from_world.translation =
        -(image.cam_from_world.rotation * center);
  }
  for (const auto& [pid, point] : truth.model.points()) {
    rec.mutable_point(pid).xyz =
        point.xyz +
        0.2 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  }
  return rec;
}

BundleAdjustmentConfig AllImages(const Reconstruction& rec) {
  BundleAdjustmentConfig config;
  for (const auto& [id, image] : rec.images) config.variable_images.insert(id);
  return config;
}

double CenterRmse(const Reconstruction& rec, const Truth& truth) {
  double sum2 = 0;
  for (const auto& [id, image] : rec.images) {
    sum2 += (image.Center() - truth.centers.at(id)).squaredNorm();
  }
  return std::sqrt(sum2 / rec.images.size());
}

TEST(RollingShutterAdjustment,
     TheModelFitsToTheNoiseWhereAGlobalShutterCannot) {
  std::mt19937 rng(7);
  const Truth truth = MakeTruth(rng);
  BundleAdjustmentOptions options;
  options.use_position_priors = true;
  Reconstruction rolling = Start(truth, kReadout, rng);
  Reconstruction global = Start(truth, 0.0, rng);
  const BundleAdjustmentSummary rs =
      BundleAdjust(options, AllImages(rolling), &rolling);
  const BundleAdjustmentSummary gs =
      BundleAdjust(options, AllImages(global), &global);
  // 0.3 px per axis is 0.42 px of error length.
  EXPECT_LT(rs.final_rmse_px, 0.45) << rs.BriefReport();
  EXPECT_GT(gs.final_rmse_px, 2 * rs.final_rmse_px) << gs.BriefReport();
  EXPECT_LT(CenterRmse(rolling, truth), 0.05);
  EXPECT_LT(CenterRmse(rolling, truth), CenterRmse(global, truth));
  EXPECT_TRUE(rs.motion_held.empty());
  // The shear each image's motion causes between its middle and top rows,
  // on the ground: within 0.75 px of the true one; the speed within a
  // quarter of the true one (the rest is taken by the turn).
  const CameraIntrinsics k = Camera();
  auto shear = [&](const Reconstruction& model, const SfmImage& image,
                   const Eigen::Vector3d& X) -> Eigen::Vector2d {
    return k.ProjectToPixel(model.CamFromWorldAtRow(image, 0) * X) -
           k.ProjectToPixel(image.cam_from_world * X);
  };
  double true_shear = 0;  // mean, pixels
  for (const auto& [id, image] : rolling.images) {
    const SfmImage& true_image = truth.model.images.at(id);
    EXPECT_NEAR(
        Eigen::Vector3d(image.motion[3], image.motion[4], image.motion[5])
            .norm(),
        kSpeed, 0.25 * kSpeed)
        << image.name;
    for (const double x : {100.0, 900.0}) {
      const Eigen::Vector2d top_pixel(x, 0);
      const Eigen::Vector3d ray = k.PixelToRay(top_pixel) * kHeight;
      const Eigen::Vector3d X = true_image.cam_from_world.Inverse() * ray;
      const Eigen::Vector2d want = shear(truth.model, true_image, X);
      true_shear += want.norm() / (2 * rolling.images.size());
      EXPECT_LT((shear(rolling, image, X) - want).norm(), 0.75)
          << image.name << ": want " << want.transpose() << ", got "
          << shear(rolling, image, X).transpose();
    }
  }
  EXPECT_GT(true_shear, 2.5);
}

// Each image's velocity on the world axes (ENU).
Eigen::Vector3d WorldVelocity(const SfmImage& image) {
  return image.cam_from_world.rotation.conjugate() *
         Eigen::Vector3d(image.motion[3], image.motion[4], image.motion[5]);
}

// With the GNSS track's velocities (capture times) the linear velocities
// start from them and are pulled to them: every speed within 1 m/s of the
// truth, where the pull to zero leaves a quarter. A track velocity the data
// contradict (the wrong way along the strip) holds the image at it, named.
TEST(RollingShutterAdjustment, TheTrackVelocityPinsTheSpeed) {
  std::mt19937 rng(7);
  const Truth truth = MakeTruth(rng);
  BundleAdjustmentOptions options;
  options.use_position_priors = true;
  Reconstruction rec = Start(truth, kReadout, rng);
  for (auto& [id, image] : rec.images)
    image.track_velocity = WorldVelocity(truth.model.images.at(id));
  Reconstruction wrong = rec;
  *wrong.images.at(3).track_velocity *= -1;
  const BundleAdjustmentSummary s = BundleAdjust(options, AllImages(rec), &rec);
  EXPECT_LT(s.final_rmse_px, 0.45) << s.BriefReport();
  EXPECT_TRUE(s.motion_held.empty());
  for (const auto& [id, image] : rec.images) {
    EXPECT_LT((WorldVelocity(image) - *image.track_velocity).norm(), 1.0)
        << image.name << ": " << WorldVelocity(image).transpose();
  }
  const BundleAdjustmentSummary held =
      BundleAdjust(options, AllImages(wrong), &wrong);
  ASSERT_EQ(held.motion_held, std::vector<int64_t>{3});
  const SfmImage& image = wrong.images.at(3);
  EXPECT_TRUE(image.motion_held);
  EXPECT_LT((WorldVelocity(image) - *image.track_velocity).norm(), 0.5);
}

// A similarity (georeferencing) moves the velocities with the model: every
// observation's error stays what it was.
TEST(RollingShutterAdjustment, ASimilarityKeepsEveryError) {
  std::mt19937 rng(9);
  Reconstruction rec = MakeTruth(rng).model;
  std::vector<double> before;
  for (const auto& [pid, point] : rec.points()) {
    for (const TrackElement& e : point.track) {
      before.push_back(rec.ReprojectionError(point.xyz, e));
    }
  }
  Sim3d sim;
  sim.scale = 3.7;
  sim.rotation = Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 2, 3).normalized());
  sim.translation = Eigen::Vector3d(100, -50, 7);
  rec.Transform(sim);
  size_t i = 0;
  for (const auto& [pid, point] : rec.points()) {
    for (const TrackElement& e : point.track) {
      EXPECT_NEAR(rec.ReprojectionError(point.xyz, e), before[i++], 1e-6);
    }
  }
}

TEST(RollingShutterAdjustment, MotionsPastWhatAFlightAllowsAreHeldAtZero) {
  std::mt19937 rng(8);
  const Truth truth = MakeTruth(rng);
  BundleAdjustmentOptions options;
  options.use_position_priors = true;
  options.max_speed_m_s = 5;  // the true 14 m/s is "too fast" here
  Reconstruction rec = Start(truth, kReadout, rng);
  const BundleAdjustmentSummary s = BundleAdjust(options, AllImages(rec), &rec);
  EXPECT_EQ(s.motion_held.size(), static_cast<size_t>(kImages));
  for (const auto& [id, image] : rec.images) {
    EXPECT_TRUE(image.motion_held);
    for (const double v : image.motion) EXPECT_EQ(v, 0.0);
  }
  // Held, the next adjustment keeps them.
  const BundleAdjustmentSummary again =
      BundleAdjust(options, AllImages(rec), &rec);
  EXPECT_TRUE(again.motion_held.empty());
  for (const auto& [id, image] : rec.images) {
    for (const double v : image.motion) EXPECT_EQ(v, 0.0);
  }
}

}  // namespace
}  // namespace obsfm
