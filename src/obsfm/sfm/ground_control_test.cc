#include "obsfm/sfm/ground_control.h"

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

}  // namespace
}  // namespace obsfm
