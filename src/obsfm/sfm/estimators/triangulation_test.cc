#include "obsfm/sfm/estimators/triangulation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace obsfm {
namespace {

// A nadir camera (looking down -z of the world: x right, y down in the
// image) at `center`, as cam_from_world.
Rigid3d NadirCamera(const Eigen::Vector3d& center) {
  // World x -> camera x, world y -> camera -y, world z -> camera -z.
  const Eigen::Quaterniond r(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  return {r, -(r * center)};
}

// Images in a row along x at 100 m, `n` of them `spacing` m apart, each
// seeing `point` once (feature 0), with the true projection; camera 1 has
// mild distortion so that the rays must be undistorted.
Reconstruction RowOfImages(int n, double spacing, const Eigen::Vector3d& point,
                           std::vector<TrackElement>* track) {
  Reconstruction rec;
  SfmCamera camera;
  camera.camera_id = 1;
  camera.intrinsics.width = 1000;
  camera.intrinsics.height = 750;
  // focal, cx, cy, k1, k2, p1, p2, k3
  const double params[kNumCameraParams] = {800, 500, 375, -0.05, 0.01, 0, 0, 0};
  camera.intrinsics.SetParams(params);
  rec.cameras[1] = camera;
  for (int i = 0; i < n; ++i) {
    SfmImage image;
    image.image_id = i + 1;
    image.camera_id = 1;
    image.registered = true;
    image.cam_from_world =
        NadirCamera({i * spacing - 0.5 * (n - 1) * spacing, 0, 100});
    image.points2D.push_back(
        camera.intrinsics.ProjectToPixel(image.cam_from_world * point));
    image.point3D_ids.push_back(-1);
    rec.images[image.image_id] = image;
    track->push_back({image.image_id, 0});
  }
  return rec;
}

// Hand-computed: cameras at the origin and at (1, 0, 0) looking along +z
// see (0.5, 0, 5) at normalised (0.1, 0) and (-0.1, 0).
TEST(Triangulation, TwoViewsMeetAtTheHandComputedPoint) {
  const Rigid3d left{};
  const Rigid3d right{Eigen::Quaterniond::Identity(), {-1, 0, 0}};
  const auto x = TriangulateDlt({left, right}, {{0.1, 0}, {-0.1, 0}});
  ASSERT_TRUE(x.has_value());
  EXPECT_NEAR((*x - Eigen::Vector3d(0.5, 0, 5)).norm(), 0, 1e-12);
  EXPECT_NEAR(TriangulationAngleDeg(*x, {0, 0, 0}, {1, 0, 0}),
              2 * std::atan(0.1) * 180 / M_PI, 1e-9);
  // Parallel rays meet at infinity: no point.
  EXPECT_FALSE(TriangulateDlt({left, right}, {{0, 0}, {0, 0}}).has_value());
}

TEST(Triangulation, WrongObservationsAreLeftOut) {
  const Eigen::Vector3d truth(3, -7, 12);
  std::vector<TrackElement> track;
  Reconstruction rec = RowOfImages(12, 8, truth, &track);
  // Images 1 and 12 (the widest baseline: the first hypotheses) see a
  // wrong feature 40 px off.
  rec.images.at(1).points2D[0] += Eigen::Vector2d(40, 0);
  rec.images.at(12).points2D[0] += Eigen::Vector2d(0, -40);
  const auto x = TriangulateTrack(rec, track, TriangulationOptions{});
  ASSERT_TRUE(x.has_value());
  EXPECT_LT((x->xyz - truth).norm(), 1e-6);
  std::vector<int64_t> kept;
  for (const TrackElement& e : x->inliers) kept.push_back(e.image_id);
  EXPECT_EQ(kept, std::vector<int64_t>({2, 3, 4, 5, 6, 7, 8, 9, 10, 11}));
}

// A track of 40 views (2 m apart) has 780 pairs; only the
// max_pair_samples widest are tried, widest first. Images 1, 2, 39 and 40
// see a wrong feature, so the 12 widest pairs (spans of 39 to 36 images,
// then (1, 36) and (2, 37)) each hold one; the 13th, (3, 38), is the first
// of right views.
TEST(Triangulation, LongTracksTryTheWidestPairsFirst) {
  const Eigen::Vector3d truth(-4, 5, 20);
  std::vector<TrackElement> track;
  Reconstruction rec = RowOfImages(40, 2, truth, &track);
  for (const int64_t id : {1, 2, 39, 40}) {
    rec.images.at(id).points2D[0] += Eigen::Vector2d(25, 25);
  }
  TriangulationOptions options;
  options.max_pair_samples = 13;
  const auto x = TriangulateTrack(rec, track, options);
  ASSERT_TRUE(x.has_value());
  EXPECT_LT((x->xyz - truth).norm(), 1e-6);
  EXPECT_EQ(x->inliers.size(), 36u);
  for (const TrackElement& e : x->inliers) {
    EXPECT_TRUE(e.image_id > 2 && e.image_id < 39) << e.image_id;
  }
  // One hypothesis fewer: none of the right views is found.
  options.max_pair_samples = 12;
  const auto wrong = TriangulateTrack(rec, track, options);
  if (wrong) {
    EXPECT_LE(wrong->inliers.size(), 4u);
    for (const TrackElement& e : wrong->inliers) {
      EXPECT_TRUE(e.image_id <= 2 || e.image_id >= 39) << e.image_id;
    }
  }
}

TEST(Triangulation, TooNarrowRaysGiveNoPoint) {
  // Two images 1 m apart at 100 m see the ground at 0.57 deg: under the
  // 1.5 deg minimum; at 0.5 deg allowed.
  const Eigen::Vector3d truth(0, 0, 0);
  std::vector<TrackElement> track;
  const Reconstruction rec = RowOfImages(2, 1, truth, &track);
  EXPECT_FALSE(TriangulateTrack(rec, track, TriangulationOptions{}));
  TriangulationOptions wide;
  wide.min_angle_deg = 0.5;
  const auto x = TriangulateTrack(rec, track, wide);
  ASSERT_TRUE(x.has_value());
  EXPECT_LT((x->xyz - truth).norm(), 1e-6);
}

TEST(Triangulation, APointBehindTheCamerasIsNoPoint) {
  // Each image sees the ground along the line that, extended backwards,
  // passes through a point 50 m above the cameras: the lines meet only
  // there, behind every camera, and no view keeps that point.
  const Eigen::Vector3d above(0, 0, 150);
  std::vector<TrackElement> track;
  Reconstruction rec = RowOfImages(4, 10, Eigen::Vector3d(0, 0, 50), &track);
  for (auto& [id, image] : rec.images) {
    const Eigen::Vector3d c = image.Center();
    const Eigen::Vector3d mirrored = 2 * c - above;
    image.points2D[0] = rec.cameras.at(1).intrinsics.ProjectToPixel(
        image.cam_from_world * mirrored);
  }
  EXPECT_FALSE(TriangulateTrack(rec, track, TriangulationOptions{}));
}

}  // namespace
}  // namespace obsfm
