#include "obsfm/scene/reconstruction.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "obsfm/testing/pinhole_images.h"

namespace obsfm {
namespace {

// Three images at x = 0, 1, 2 with four features each (f 100 px,
// principal point (50, 50)).
Reconstruction ThreeImages() { return PinholeImagesAlongX(3, 4); }

TEST(Reconstruction, TracksAndTheImagesFeaturesNameEachOther) {
  Reconstruction rec = ThreeImages();
  const int64_t a = rec.AddPoint({0, 0, 10}, {{1, 0}, {2, 1}});
  const int64_t b = rec.AddPoint({1, 1, 10}, {{1, 2}, {2, 3}, {3, 0}});
  EXPECT_NE(a, b);
  EXPECT_EQ(rec.images[1].point3D_ids, (std::vector<int64_t>{a, -1, b, -1}));
  EXPECT_EQ(rec.images[2].point3D_ids, (std::vector<int64_t>{-1, a, -1, b}));
  EXPECT_EQ(rec.images[3].point3D_ids[0], b);
  EXPECT_EQ(rec.NumObservations(), 5u);
  EXPECT_EQ(rec.images[1].NumPoints3D(), 2u);

  rec.AddObservation(a, {3, 2});
  EXPECT_EQ(rec.images[3].point3D_ids[2], a);
  EXPECT_EQ(rec.point(a).track.size(), 3u);
  EXPECT_EQ(rec.NumObservations(), 6u);
}

TEST(Reconstruction, APointLeftWithOneObservationIsDeletedEverywhere) {
  Reconstruction rec = ThreeImages();
  const int64_t p = rec.AddPoint({0, 0, 10}, {{1, 0}, {2, 1}, {3, 2}});
  rec.DeleteObservation(p, {3, 2});
  ASSERT_EQ(rec.points().count(p), 1u);  // two are left: a point still
  EXPECT_EQ(rec.images[3].point3D_ids[2], -1);
  EXPECT_EQ(rec.point(p).track.size(), 2u);
  rec.DeleteObservation(p, {1, 0});
  EXPECT_EQ(rec.points().count(p), 0u);
  EXPECT_EQ(rec.images[1].point3D_ids[0], -1);
  EXPECT_EQ(rec.images[2].point3D_ids[1], -1);  // the last one's image too
  EXPECT_EQ(rec.NumObservations(), 0u);

  const int64_t q = rec.AddPoint({0, 0, 10}, {{1, 0}, {2, 1}});
  rec.DeletePoint(q);
  EXPECT_TRUE(rec.points().empty());
  EXPECT_EQ(rec.images[1].point3D_ids[0], -1);
}

TEST(Reconstruction, ReprojectionErrorByHand) {
  Reconstruction rec = ThreeImages();
  // (0.1, 0.2, 1) seen from image 1 projects to (50 + 10, 50 + 20); the
  // observation 3 px right and 4 down is 5 px off. From image 2 (centre at
  // x = 1) it is (-0.9, 0.2, 1): pixel (-40, 70).
  rec.images[1].points2D[0] = {63, 74};
  rec.images[2].points2D[1] = {-40, 70};
  const Eigen::Vector3d x(0.1, 0.2, 1);
  EXPECT_NEAR(rec.ReprojectionError(x, {1, 0}), 5.0, 1e-9);
  EXPECT_NEAR(rec.ReprojectionError(x, {2, 1}), 0.0, 1e-9);
  // Behind the camera: infinite.
  EXPECT_TRUE(std::isinf(rec.ReprojectionError({0, 0, -1}, {1, 0})));
  EXPECT_EQ(rec.images[2].Center(), Eigen::Vector3d(1, 0, 0));
}

TEST(Reconstruction, ASimilarityMovesPointsAndCamerasAlike) {
  Reconstruction rec = ThreeImages();
  const Eigen::Vector3d x(0.4, -0.3, 8);
  for (int64_t id = 1; id <= 3; ++id) {
    // Each observation exactly where the point projects.
    const Eigen::Vector3d c = rec.images[id].cam_from_world * x;
    rec.images[id].points2D[0] = {50 + 100 * c.x() / c.z(),
                                  50 + 100 * c.y() / c.z()};
  }
  const int64_t p = rec.AddPoint(x, {{1, 0}, {2, 0}, {3, 0}});
  Sim3d sim;
  sim.scale = 2.5;
  sim.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized());
  sim.translation = {10, -20, 30};
  rec.Transform(sim);
  EXPECT_LT((rec.point(p).xyz - sim * x).norm(), 1e-12);
  EXPECT_LT((rec.images[2].Center() - sim * Eigen::Vector3d(1, 0, 0)).norm(),
            1e-12);
  // The images still see the point where they did.
  for (int64_t id = 1; id <= 3; ++id) {
    EXPECT_NEAR(rec.ReprojectionError(rec.point(p).xyz, {id, 0}), 0, 1e-9);
  }
}

TEST(Reconstruction, FilteringDropsTheFarObservationAndTheNarrowPoint) {
  Reconstruction rec = ThreeImages();
  // Point p: seen exactly by images 1 and 2, 20 px off in image 3.
  const Eigen::Vector3d x(1, 0, 5);
  for (int64_t id = 1; id <= 3; ++id) {
    const Eigen::Vector3d c = rec.images[id].cam_from_world * x;
    rec.images[id].points2D[0] = {50 + 100 * c.x() / c.z(),
                                  50 + 100 * c.y() / c.z()};
  }
  rec.images[3].points2D[0].x() += 20;
  const int64_t p = rec.AddPoint(x, {{1, 0}, {2, 0}, {3, 0}});
  // Point q: 1000 m away, its rays 1 m apart meet at under 0.06 deg.
  const Eigen::Vector3d far(0.5, 0, 1000);
  for (int64_t id = 1; id <= 2; ++id) {
    const Eigen::Vector3d c = rec.images[id].cam_from_world * far;
    rec.images[id].points2D[1] = {50 + 100 * c.x() / c.z(),
                                  50 + 100 * c.y() / c.z()};
  }
  const int64_t q = rec.AddPoint(far, {{1, 1}, {2, 1}});
  EXPECT_EQ(rec.FilterPoints(4.0, 1.5), 3u);  // one of p's, both of q's
  ASSERT_EQ(rec.points().count(p), 1u);
  EXPECT_EQ(rec.point(p).track.size(), 2u);
  EXPECT_EQ(rec.images[3].point3D_ids[0], -1);
  EXPECT_EQ(rec.points().count(q), 0u);
}

TEST(Rigid3d, AnInverseUndoesTheTransform) {
  Rigid3d t;
  t.rotation = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0, 0.6, 0.8));
  t.translation = {3, -4, 5};
  const Eigen::Vector3d x(0.25, 7, -2);
  EXPECT_LT((t.Inverse() * (t * x) - x).norm(), 1e-12);
  EXPECT_LT((t * (t.Inverse() * x) - x).norm(), 1e-12);
}

}  // namespace
}  // namespace obsfm
