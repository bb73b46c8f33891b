#include "obsfm/sfm/incremental/incremental_mapper.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <set>

#include "obsfm/sfm/bundle_adjustment/bundle_adjustment.h"
#include "obsfm/sfm/georeferencing/georeference.h"
#include "obsfm/testing/synthetic_scene.h"

namespace obsfm {
namespace {

// A local adjustment around one image whose pose was knocked off (0.2 deg,
// 0.5 m), as the mapper runs it: the image and its six most connected
// neighbours, points fixed by three or more other images held unless the
// knocked image sees them. The held points must not move, the others must,
// the image must come back to where the full adjustment had it, and the
// problem must be smaller than with every point refined.
void CheckLocalAdjustmentHoldsFixedPoints(const Reconstruction& mapped) {
  const int64_t focus = mapped.RegisteredImageIds()[40];
  std::map<int64_t, size_t> shared;
  for (const int64_t pid : mapped.images.at(focus).point3D_ids) {
    if (pid < 0) continue;
    for (const TrackElement& e : mapped.point(pid).track)
      if (e.image_id != focus) ++shared[e.image_id];
  }
  std::vector<std::pair<size_t, int64_t>> ranked;
  for (const auto& [id, n] : shared) ranked.push_back({n, id});
  std::sort(ranked.rbegin(), ranked.rend());
  BundleAdjustmentConfig config;
  config.variable_images.insert(focus);
  for (size_t i = 0; i < 6; ++i)
    config.variable_images.insert(ranked[i].second);
  config.focus_image = focus;
  BundleAdjustmentOptions options;
  options.max_num_iterations = 25;

  auto knocked = [&] {
    Reconstruction rec = mapped;
    Rigid3d& pose = rec.images.at(focus).cam_from_world;
    pose.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(
                        0.2 * M_PI / 180, Eigen::Vector3d::UnitX())) *
                    pose.rotation;
    pose.translation += Eigen::Vector3d(0.5, 0, 0);
    return rec;
  };
  Reconstruction all = knocked();
  const BundleAdjustmentSummary all_summary =
      BundleAdjust(options, config, &all);
  config.hold_points_min_constant_observations = 3;
  Reconstruction held = knocked();
  const BundleAdjustmentSummary held_summary =
      BundleAdjust(options, config, &held);
  std::printf("local BA, all points: %s\nlocal BA, points held: %s\n",
              all_summary.BriefReport().c_str(),
              held_summary.BriefReport().c_str());
  EXPECT_LT(held_summary.residuals, 0.8 * all_summary.residuals);

  size_t held_points = 0, moved_points = 0;
  for (const auto& [pid, point] : held.points()) {
    const SfmPoint& before = mapped.point(pid);
    int constant = 0, variable = 0;
    bool seen_by_focus = false;
    for (const TrackElement& e : before.track) {
      seen_by_focus |= e.image_id == focus;
      config.variable_images.count(e.image_id) ? ++variable : ++constant;
    }
    if (variable == 0) continue;
    if (constant >= 3 && (!seen_by_focus || variable <= 1)) {
      ++held_points;
      EXPECT_EQ(point.xyz, before.xyz) << "point " << pid;
    } else if (point.xyz != before.xyz) {
      ++moved_points;
    }
  }
  EXPECT_GT(held_points, 100u);
  EXPECT_GT(moved_points, 100u);
  for (const Reconstruction* rec : {&all, &held}) {
    const Rigid3d& pose = rec->images.at(focus).cam_from_world;
    const Rigid3d& reference = mapped.images.at(focus).cam_from_world;
    EXPECT_LT(pose.rotation.angularDistance(reference.rotation) * 180 / M_PI,
              0.01);
    EXPECT_LT(
        (rec->images.at(focus).Center() - mapped.images.at(focus).Center())
            .norm(),
        0.05);
  }
}

// The iterative solver (implicit Schur complement, used above a few hundred
// images) against the dense direct one on the same global adjustment: poses
// knocked off (0.05 deg, 0.2 m, a pixel or two) and points displaced (5 cm),
// both must bring the model back to the truth as closely.
void CheckIterativeSolverMatchesDense(const Reconstruction& mapped,
                                      const SyntheticScene& scene) {
  auto knocked = [&] {
    Reconstruction rec = mapped;
    int i = 0;
    for (const int64_t id : rec.RegisteredImageIds()) {
      Rigid3d& pose = rec.images.at(id).cam_from_world;
      const double sign = (i++ % 2) ? 1 : -1;
      pose.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(
                          sign * 0.05 * M_PI / 180, Eigen::Vector3d::UnitY())) *
                      pose.rotation;
      pose.translation += Eigen::Vector3d(0, sign * 0.2, 0);
    }
    std::vector<int64_t> points;
    for (const auto& [pid, point] : rec.points()) points.push_back(pid);
    for (const int64_t pid : points) {
      rec.mutable_point(pid).xyz += Eigen::Vector3d(0.05, -0.05, 0.05);
    }
    return rec;
  };
  BundleAdjustmentConfig config;
  const std::vector<int64_t> ids = mapped.RegisteredImageIds();
  config.variable_images.insert(ids.begin(), ids.end());
  config.gauge_image1 = ids[0];
  config.gauge_image2 = ids[1];
  config.refine_intrinsics = true;
  BundleAdjustmentOptions dense_options;
  dense_options.max_num_iterations = 50;
  BundleAdjustmentOptions iterative_options = dense_options;
  iterative_options.max_images_dense = iterative_options.max_images_sparse = 0;
  iterative_options.max_mean_track_length_sparse = 0;
  Reconstruction dense = knocked(), iterative = knocked();
  const BundleAdjustmentSummary d = BundleAdjust(dense_options, config, &dense);
  const BundleAdjustmentSummary it =
      BundleAdjust(iterative_options, config, &iterative);
  std::printf("dense: %s (%s)\niterative: %s (%s)\n", d.BriefReport().c_str(),
              d.times.Report().c_str(), it.BriefReport().c_str(),
              it.times.Report().c_str());
  EXPECT_GT(d.initial_rmse_px, 2 * d.final_rmse_px);  // there was work
  EXPECT_NEAR(it.final_rmse_px, d.final_rmse_px, 0.005);
  EXPECT_GT(it.times.linear_solver_s, 0);
  // Both stop at the cost's relative tolerance in a valley a centimetre or
  // so wide: each must be as close to the truth as the other.
  const PoseErrors de = ErrorsAgainstTruth(dense, scene);
  const PoseErrors ie = ErrorsAgainstTruth(iterative, scene);
  std::printf(
      "against the truth: dense %.4f m %.4f deg, iterative %.4f m "
      "%.4f deg\n",
      de.center_rmse_m, de.rotation_rmse_deg, ie.center_rmse_m,
      ie.rotation_rmse_deg);
  EXPECT_LT(ie.center_rmse_m, 1.1 * de.center_rmse_m + 0.005);
  EXPECT_LT(ie.rotation_rmse_deg, 1.1 * de.rotation_rmse_deg + 0.001);
  for (const auto& [id, camera] : dense.cameras) {
    EXPECT_NEAR(iterative.cameras.at(id).intrinsics.focal_px,
                camera.intrinsics.focal_px, 0.1)
        << "camera " << id;
  }
}

// A five-camera oblique block, sigma 0.5 px,
// 10 % wrong matches in every pair, focal priors 2 % off, no distortion prior.
TEST(IncrementalMapper, SyntheticObliqueBlockIsRecovered) {
  SyntheticSceneOptions options;
  const SyntheticScene scene = MakeSyntheticScene(options);
  const size_t n = scene.input.scene.images.size();
  ASSERT_EQ(n, 90u);
  MapperSummary summary;
  const std::vector<Reconstruction> models =
      RunIncrementalMapper(scene.input, IncrementalMapperOptions{}, &summary);
  ASSERT_EQ(models.size(), 1u);
  Reconstruction rec = models[0];
  EXPECT_EQ(rec.NumRegistered(), n);

  // Tolerances from the noise: a ray's angular error is 0.5 / 800 rad, about
  // 9 cm at the 140 m of an oblique ray; each camera sees hundreds of points,
  // so its centre is good to a few cm and its rotation to a few
  // thousandths of a degree. Bounds: 3 x the single-ray error.
  const PoseErrors errors = ErrorsAgainstTruth(rec, scene);
  std::printf("centre RMSE %.4f m, rotation RMSE %.4f deg, %zu points\n",
              errors.center_rmse_m, errors.rotation_rmse_deg,
              rec.points().size());
  EXPECT_LT(errors.center_rmse_m, 0.26);
  EXPECT_LT(errors.rotation_rmse_deg, 3 * 0.5 / 800 * 180 / M_PI);
  // Reprojection RMSE at the noise: |r| of a 2D Gaussian of sigma 0.5 has
  // an RMS of 0.707 px.
  const double rmse = rec.UpdateErrors();
  std::printf("reprojection RMSE %.3f px\n", rmse);
  EXPECT_GT(rmse, 0.5);
  EXPECT_LT(rmse, 0.85);
  CheckLocalAdjustmentHoldsFixedPoints(rec);
  // Self-calibration: focal within 0.5 %, k1 within 0.01.
  for (const auto& [id, camera] : rec.cameras) {
    const CameraIntrinsics& truth = scene.true_cameras.at(id);
    EXPECT_NEAR(camera.intrinsics.focal_px, truth.focal_px,
                0.005 * truth.focal_px)
        << "camera " << id;
    EXPECT_NEAR(camera.intrinsics.k1, truth.k1, 0.01) << "camera " << id;
  }

  // Georeferencing to the GNSS priors (sigma 2 m): scale and frame of the
  // truth, centres within a few sigma of it; no prior is an outlier at the
  // default 3 x |sigma| (10.4 m).
  const GeoreferenceResult geo = GeoreferenceToPriors({}, &rec);
  ASSERT_TRUE(geo.ok);
  EXPECT_EQ(geo.inliers, n);
  double error2 = 0;
  for (const int64_t id : rec.RegisteredImageIds()) {
    const Eigen::Vector3d truth =
        scene.true_cam_from_world.at(id).Inverse().translation;
    error2 += (rec.images.at(id).Center() - truth).squaredNorm();
  }
  // The fit averages 90 priors: about 2 m / sqrt(90) x a few.
  EXPECT_LT(std::sqrt(error2 / n), 1.0);
  CheckIterativeSolverMatchesDense(rec, scene);  // in metres now

  // Rig constraints: one pose per exposure (five images), cam_from_rig
  // estimated then refined, GNSS priors. The rig must match the true mounts
  // and keep the poses as good as before.
  Reconstruction rig = rec;
  for (auto& [id, image] : rig.images) image.exposure = (id - 1) / 5;
  rig.EstimateCamFromRig();
  ASSERT_EQ(rig.cam_from_rig.size(), 5u);
  BundleAdjustmentOptions rig_ba;
  rig_ba.use_position_priors = true;
  rig_ba.rig_constraints = true;
  rig_ba.refine_cam_from_rig = true;
  BundleAdjustmentConfig rig_config;
  for (const int64_t id : rig.RegisteredImageIds()) {
    rig_config.variable_images.insert(id);
  }
  rig_config.refine_intrinsics = true;
  const BundleAdjustmentSummary rig_summary =
      BundleAdjust(rig_ba, rig_config, &rig);
  std::printf("rig BA: %s\n", rig_summary.BriefReport().c_str());
  EXPECT_LT(rig_summary.final_rmse_px, 0.85);
  const PoseErrors rig_errors = ErrorsAgainstTruth(rig, scene);
  EXPECT_LT(rig_errors.center_rmse_m, 0.26);
  EXPECT_LT(rig_errors.rotation_rmse_deg, 3 * 0.5 / 800 * 180 / M_PI);
  for (int64_t e = 0; e < 18; ++e) {
    const int64_t ref = 5 * e + 1;
    for (int c = 0; c < 5; ++c) {
      const int64_t id = ref + c;
      const Rigid3d& cam_from_rig = rig.cam_from_rig.at(c + 1);
      const Eigen::Quaterniond rel =
          rig.images.at(id).cam_from_world.rotation *
          rig.images.at(ref).cam_from_world.rotation.conjugate();
      EXPECT_LT(rel.angularDistance(cam_from_rig.rotation), 1e-9);
      const Eigen::Quaterniond truth =
          scene.true_cam_from_world.at(id).rotation *
          scene.true_cam_from_world.at(ref).rotation.conjugate();
      EXPECT_LT(rel.angularDistance(truth) * 180 / M_PI, 0.05) << id;
    }
  }

  // Absolute BA with 4 control points (survey sigma 2 cm), 10 check points,
  // marked at 0.5 px: a check point is triangulated from >= 3 rays of
  // 0.5 / 800 x 100-140 m = 6-9 cm each, so its error is a few cm; the
  // bound is 10 cm an axis, against the 0.1-1 m left by the GNSS fit.
  const std::vector<GroundControlPoint> gcps =
      MakeSyntheticGcps(scene, 4, 10, 0.5, 7);
  ASSERT_EQ(gcps.size(), 14u);
  double before2 = 0;
  for (const GroundControlPoint& g : gcps) {
    const auto x = TriangulateGcp(rec, g);
    ASSERT_TRUE(x);
    before2 += (*x - g.known).squaredNorm();
  }
  std::printf("GCP error after the GNSS fit only: %.3f m RMS\n",
              std::sqrt(before2 / gcps.size()));
  GroundControlOptions gcp_options;
  const GroundControlReport report =
      AdjustWithGroundControl(gcp_options, true, gcps, &rec);
  EXPECT_TRUE(report.adjusted);
  EXPECT_EQ(report.control_used, 4u);
  EXPECT_EQ(report.check_used, 10u);
  std::printf("check RMSE %.3f %.3f %.3f m, control RMSE %.3f %.3f %.3f m\n",
              report.check_rmse_m.x(), report.check_rmse_m.y(),
              report.check_rmse_m.z(), report.control_rmse_m.x(),
              report.control_rmse_m.y(), report.control_rmse_m.z());
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(report.check_rmse_m[k], 0.10) << "axis " << k;
    EXPECT_LT(report.control_rmse_m[k], 0.10) << "axis " << k;
  }
}

// As sparse as MST-Expansion leaves a block: each image's two strongest
// pairs only (165 images, 303 pairs), 10 % wrong matches. Every image is
// oriented: a registration counts only correspondences backed by a direct
// match (wrong matches join tracks), and an image that failed is tried
// again once another of its partners is registered. (Before either, 156
// and then 163 of 165 images were oriented.)
TEST(IncrementalMapper, ASparsePairSetOrientsEveryImage) {
  SyntheticSceneOptions options;
  options.exposures_per_strip = 11;
  options.pairs_per_image = 2;
  const SyntheticScene scene = MakeSyntheticScene(options);
  ASSERT_EQ(scene.input.scene.images.size(), 165u);
  ASSERT_LT(scene.input.pairs.size(), 2 * 165u);

  MapperSummary summary;
  const std::vector<Reconstruction> models =
      RunIncrementalMapper(scene.input, IncrementalMapperOptions{}, &summary);
  ASSERT_EQ(models.size(), 1u);
  EXPECT_EQ(models[0].NumRegistered(), 165u) << [&] {
    std::string why;
    for (const auto& [name, reason] : summary.unregistered) {
      why += name + ": " + reason + "\n";
    }
    return why;
  }();
  const PoseErrors errors = ErrorsAgainstTruth(models[0], scene);
  EXPECT_LT(errors.center_rmse_m, 0.26);
  EXPECT_LT(errors.rotation_rmse_deg, 3 * 0.5 / 800 * 180 / M_PI);
}

TEST(IncrementalMapper, ImagesWithoutPairsAreReported) {
  SyntheticSceneOptions options;
  options.strips = 2;
  options.exposures_per_strip = 4;
  options.oblique_rig = false;
  SyntheticScene scene = MakeSyntheticScene(options);
  AddImageWithoutPairs(&scene, 999, "lonely.jpg");
  MapperSummary summary;
  const auto models =
      RunIncrementalMapper(scene.input, IncrementalMapperOptions{}, &summary);
  ASSERT_EQ(models.size(), 1u);
  EXPECT_EQ(models[0].NumRegistered(), 8u);
  ASSERT_TRUE(summary.unregistered.count("lonely.jpg"));
  EXPECT_EQ(summary.unregistered.at("lonely.jpg"), "no verified pair");
}

// An image left with few correspondences (those of 20 of its features, a
// tenth of them wrong) in a nadir block of two strips: too few to register
// on their own (30), enough with a pose its GNSS and attitude priors
// (sigma 2 m, 2 deg) support; not with a GNSS prior 100 m off, and the
// reason names the disagreement.
struct WeakImageCase {
  SyntheticScene scene;
  int64_t weak = 0;
  std::string name;
};

WeakImageCase MakeWeakImageCase() {
  SyntheticSceneOptions options;
  options.strips = 2;
  options.exposures_per_strip = 6;
  options.oblique_rig = false;
  WeakImageCase c{MakeSyntheticScene(options), 9, ""};
  c.name = c.scene.input.scene.images.at(c.weak).name;
  std::set<uint32_t> kept;
  for (const VerifiedPair& pair : c.scene.input.pairs) {
    if (pair.image_id1 != c.weak && pair.image_id2 != c.weak) continue;
    for (const FeatureMatch& m : pair.inlier_matches) {
      if (kept.size() >= 20) break;
      kept.insert(pair.image_id1 == c.weak ? m.idx1 : m.idx2);
    }
  }
  for (VerifiedPair& pair : c.scene.input.pairs) {
    if (pair.image_id1 != c.weak && pair.image_id2 != c.weak) continue;
    std::vector<FeatureMatch> left;
    for (const FeatureMatch& m : pair.inlier_matches) {
      if (kept.count(pair.image_id1 == c.weak ? m.idx1 : m.idx2))
        left.push_back(m);
    }
    pair.inlier_matches = left;
  }
  return c;
}

TEST(IncrementalMapper, PriorsSupportAnImageWithFewCorrespondences) {
  const WeakImageCase c = MakeWeakImageCase();
  const size_t n = c.scene.input.scene.images.size();

  IncrementalMapperOptions off;
  off.prior_pose_min_num_inliers = 0;
  MapperSummary without;
  const auto alone = RunIncrementalMapper(c.scene.input, off, &without);
  ASSERT_EQ(alone.size(), 1u);
  EXPECT_EQ(alone[0].NumRegistered(), n - 1);
  ASSERT_TRUE(without.unregistered.count(c.name));
  EXPECT_NE(without.unregistered.at(c.name).find("pose estimation failed"),
            std::string::npos)
      << without.unregistered.at(c.name);

  MapperSummary with;
  const auto models = RunIncrementalMapper(c.scene.input, {}, &with);
  ASSERT_EQ(models.size(), 1u);
  ASSERT_EQ(models[0].NumRegistered(), n) << [&] {
    std::string why;
    for (const auto& [name, reason] : with.unregistered)
      why += name + ": " + reason + "\n";
    return why;
  }();
  ASSERT_TRUE(with.registration.count(c.name));
  const ImageRegistration& how = with.registration.at(c.name);
  EXPECT_EQ(how.rule, "priors");
  EXPECT_GE(how.inliers, 12u);
  EXPECT_LE(how.inliers, 20u);
  EXPECT_LT(how.agreement.center_sigmas, 3.0);
  EXPECT_GE(how.agreement.rotation_error_deg, 0.0);
  EXPECT_LT(how.agreement.rotation_error_deg, 10.0);
  size_t by_rule[3] = {0, 0, 0};
  for (const auto& [name, r] : with.registration) {
    by_rule[r.rule == "initial pair" ? 0 : r.rule == "2D-3D" ? 1 : 2]++;
  }
  EXPECT_EQ(by_rule[0], 2u);
  EXPECT_EQ(by_rule[1], n - 3);
  EXPECT_EQ(by_rule[2], 1u);
  // The weak image's pose, from a few correspondences and held by the rest
  // of the block's points: within 0.5 m and 0.2 deg of the truth after the
  // similarity of the whole block (the others' errors are a few cm).
  Reconstruction weak_only = models[0];
  const Reconstruction& rec = models[0];
  const PoseErrors all = ErrorsAgainstTruth(rec, c.scene);
  EXPECT_LT(all.center_rmse_m, 0.5);
  for (auto& [id, image] : weak_only.images) {
    if (id != c.weak) continue;
    const Sim3d truth_from_model = [&] {
      std::vector<Eigen::Vector3d> src, dst;
      for (const int64_t i : rec.RegisteredImageIds()) {
        src.push_back(rec.images.at(i).Center());
        dst.push_back(c.scene.true_cam_from_world.at(i).Inverse().translation);
      }
      return EstimateSim3(src, dst);
    }();
    const Eigen::Vector3d truth =
        c.scene.true_cam_from_world.at(id).Inverse().translation;
    EXPECT_LT((truth_from_model * image.Center() - truth).norm(), 0.5);
    const Eigen::Quaterniond r =
        image.cam_from_world.rotation * truth_from_model.rotation.conjugate();
    EXPECT_LT(r.angularDistance(c.scene.true_cam_from_world.at(id).rotation) *
                  180 / M_PI,
              0.2);
  }

  WeakImageCase wrong = MakeWeakImageCase();
  *wrong.scene.input.scene.images.at(wrong.weak).prior_center +=
      Eigen::Vector3d(100, 0, 0);
  MapperSummary refused;
  const auto kept = RunIncrementalMapper(wrong.scene.input, {}, &refused);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].NumRegistered(), n - 1);
  ASSERT_TRUE(refused.unregistered.count(wrong.name));
  EXPECT_NE(refused.unregistered.at(wrong.name).find("its priors disagree"),
            std::string::npos)
      << refused.unregistered.at(wrong.name);
  EXPECT_FALSE(refused.registration.count(wrong.name));
}

}  // namespace
}  // namespace obsfm
