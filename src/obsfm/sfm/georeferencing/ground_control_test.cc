#include "obsfm/sfm/georeferencing/ground_control.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace obsfm {
namespace {

// Two nadir cameras 100 m up, 40 m apart, in a model frame of their own
// (a third of the GCP frame's scale, turned, shifted); the control points
// observed without noise.
struct TwoCameras {
  Reconstruction model;
  Sim3d model_from_gcp;
  Eigen::Vector3d center1_in_gcp_frame{0, 0, 100};
};

TwoCameras MakeTwoCameras() {
  TwoCameras t;
  t.model_from_gcp.scale = 1.0 / 3;
  t.model_from_gcp.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ());
  t.model_from_gcp.translation = Eigen::Vector3d(3, -2, 1);
  SfmCamera camera;
  camera.camera_id = 1;
  camera.intrinsics.width = 1000;
  camera.intrinsics.height = 1000;
  camera.intrinsics.focal_px = 1000;
  camera.intrinsics.cx = camera.intrinsics.cy = 500;
  camera.prior = camera.intrinsics;
  camera.focal_known = true;
  t.model.cameras[1] = camera;
  const Eigen::Quaterniond down(
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  for (int i = 0; i < 2; ++i) {
    SfmImage image;
    image.image_id = i + 1;
    image.name = std::to_string(i + 1);
    image.camera_id = 1;
    image.registered = true;
    image.cam_from_world.rotation = down;
    image.cam_from_world.translation =
        -(down * Eigen::Vector3d(40.0 * i, 0, 100));
    t.model.images[image.image_id] = image;
  }
  return t;
}

// Control points at `known` (GCP frame), observed by both cameras; then
// the cameras put in the model frame.
std::vector<GroundControlPoint> Observe(
    TwoCameras* t, const std::vector<Eigen::Vector3d>& known) {
  std::vector<GroundControlPoint> gcps;
  for (size_t k = 0; k < known.size(); ++k) {
    GroundControlPoint g;
    g.name = "gcp" + std::to_string(k);
    g.known = known[k];
    g.line = static_cast<int>(k) + 2;
    for (const auto& [id, image] : t->model.images) {
      g.observations.push_back(
          {id, t->model.cameras.at(1).intrinsics.ProjectToPixel(
                   image.cam_from_world * known[k])});
    }
    gcps.push_back(g);
  }
  t->model.Transform(t->model_from_gcp);
  return gcps;
}

// Four control points spread over the ground put the model in their frame.
TEST(GroundControl, SpreadControlPointsPutTheModelInTheirFrame) {
  TwoCameras t = MakeTwoCameras();
  const auto gcps =
      Observe(&t, {{-10, -15, 0}, {50, -10, 2}, {45, 20, 1}, {-5, 18, -1}});
  const GroundControlReport report =
      AdjustWithGroundControl({}, false, gcps, &t.model);
  EXPECT_TRUE(report.adjusted);
  EXPECT_LT((t.model.images.at(1).Center() - t.center1_in_gcp_frame).norm(),
            0.05);
}

// Three on a line (a road's centre line) fix no turn about it: refused,
// the model left as it was.
TEST(GroundControl, ControlPointsOnALineAreRefusedWithoutGnss) {
  TwoCameras t = MakeTwoCameras();
  const auto gcps = Observe(&t, {{-10, 0, 0}, {20, 0.01, 0}, {50, -0.01, 0}});
  const Eigen::Vector3d before = t.model.images.at(1).Center();
  const GroundControlReport report =
      AdjustWithGroundControl({}, false, gcps, &t.model);
  EXPECT_FALSE(report.adjusted);
  ASSERT_FALSE(report.warnings.empty());
  EXPECT_NE(report.warnings.back().find("about a line"), std::string::npos)
      << report.warnings.back();
  EXPECT_NEAR((t.model.images.at(1).Center() - before).norm(), 0.0, 1e-12);
}

// Six nadir cameras 100 m up on a 100 m grid, already in the GCP frame,
// with GNSS priors (3 m) offset by `gnss_bias`; control points observed
// without noise at `seen`, surveyed at `surveyed`.
struct GnssBlock {
  Reconstruction model;
  std::vector<GroundControlPoint> gcps;
};

GnssBlock MakeGnssBlock(const std::vector<Eigen::Vector3d>& seen,
                        const std::vector<Eigen::Vector3d>& surveyed,
                        const Eigen::Vector3d& gnss_bias) {
  GnssBlock b;
  b.model = MakeTwoCameras().model;
  const SfmImage first = b.model.images.at(1);
  b.model.images.clear();
  for (int i = 0; i < 6; ++i) {
    SfmImage image = first;
    image.image_id = i + 1;
    image.name = std::to_string(i + 1);
    const Eigen::Vector3d center(100.0 * (i % 3), 100.0 * (i / 3), 100);
    image.cam_from_world.translation =
        -(image.cam_from_world.rotation * center);
    image.prior_center = center + gnss_bias;
    image.prior_sigma = Eigen::Vector3d::Constant(3.0);
    b.model.images[image.image_id] = image;
  }
  // Tie points on a 10 m grid of gently rolling ground, seen by all.
  const CameraIntrinsics& intrinsics = b.model.cameras.at(1).intrinsics;
  for (int x = 0; x <= 200; x += 10) {
    for (int y = 0; y <= 100; y += 10) {
      const Eigen::Vector3d xyz(x, y, 2 * std::sin(x * 0.05 + y * 0.03));
      std::vector<TrackElement> track;
      for (auto& [id, image] : b.model.images) {
        track.push_back({id, static_cast<uint32_t>(image.points2D.size())});
        image.points2D.push_back(
            intrinsics.ProjectToPixel(image.cam_from_world * xyz));
        image.point3D_ids.push_back(-1);
      }
      b.model.AddPoint(xyz, track);
    }
  }
  for (size_t k = 0; k < seen.size(); ++k) {
    GroundControlPoint g;
    g.name = "gcp" + std::to_string(k);
    g.known = surveyed[k];
    g.line = static_cast<int>(k) + 2;
    for (const auto& [id, image] : b.model.images) {
      g.observations.push_back(
          {id, b.model.cameras.at(1).intrinsics.ProjectToPixel(
                   image.cam_from_world * seen[k])});
    }
    b.gcps.push_back(g);
  }
  return b;
}

GroundControlOptions WithGnss() {
  GroundControlOptions options;
  options.ba.use_position_priors = true;
  options.ba.refine_focal = false;
  options.ba.refine_radial = false;
  return options;
}

const std::vector<Eigen::Vector3d> kGround = {
    {0, 0, 0}, {200, 0, 1}, {200, 100, 2}, {0, 100, -1}};

// A GNSS 30 m too high (barometric heights) is what control corrects.
TEST(GroundControl, ACommonGnssOffsetIsCorrectedNotRolledBack) {
  GnssBlock b = MakeGnssBlock(kGround, kGround, {0, 0, 30});
  const GroundControlReport report =
      AdjustWithGroundControl(WithGnss(), true, b.gcps, &b.model);
  EXPECT_TRUE(report.adjusted);
  EXPECT_FALSE(report.rolled_back);
  EXPECT_LT(report.gnss_spread_sigmas.second, 1.0);
  EXPECT_LT(
      (b.model.images.at(5).Center() - Eigen::Vector3d(100, 100, 100)).norm(),
      0.05);
  EXPECT_LT(report.control_rmse_m.norm(), 0.01);
}

// Control surveyed a hundred times too close together (a unit slip) is
// met best by shrinking the block onto it, far from every GNSS position:
// the adjustment is undone, the model kept.
TEST(GroundControl, ControlThatContradictsTheGnssIsRolledBack) {
  const Eigen::Vector3d middle(100, 50, 0);
  std::vector<Eigen::Vector3d> shrunk;
  for (const Eigen::Vector3d& x : kGround) {
    shrunk.push_back(middle + 0.01 * (x - middle));
  }
  GnssBlock b = MakeGnssBlock(kGround, shrunk, {0, 0, 0});
  const Eigen::Vector3d before = b.model.images.at(5).Center();
  const GroundControlReport report =
      AdjustWithGroundControl(WithGnss(), true, b.gcps, &b.model);
  EXPECT_TRUE(report.rolled_back);
  EXPECT_FALSE(report.adjusted);
  EXPECT_GT(report.gnss_spread_sigmas.second, kMaxGnssSpreadSigmas);
  ASSERT_FALSE(report.warnings.empty());
  EXPECT_NE(report.warnings.back().find("rolled back"), std::string::npos)
      << report.warnings.back();
  EXPECT_NEAR((b.model.images.at(5).Center() - before).norm(), 0.0, 1e-9);
  // The residuals are the kept model's: metres, not the shrunk block's 0.
  EXPECT_GT(report.control_rmse_m.norm(), 10.0);
}

}  // namespace
}  // namespace obsfm
