#include "obsfm/synthetic/scene_renderer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>

#include "obsfm/feature/sift.h"
#include "obsfm/matching/matcher.h"
#include "obsfm/priors/attitude.h"
#include "obsfm/priors/camera_pose.h"
#include "obsfm/synthetic/procedural_texture.h"
#include "obsfm/synthetic/urban_scene.h"

namespace obsfm {
namespace {

CameraIntrinsics Camera(int width = 480, int height = 320) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.focal_px = 400;
  k.cx = width / 2.0 + 3.2;
  k.cy = height / 2.0 - 2.1;
  k.k1 = -0.06;
  k.k2 = 0.02;
  k.p1 = 0.001;
  return k;
}

// A camera at `center` looking down, tilted by `tilt_deg` toward +y.
CameraPose LookDown(const Eigen::Vector3d& center, double tilt_deg) {
  const Eigen::Matrix3d down =
      (Eigen::Matrix3d() << 1, 0, 0, 0, -1, 0, 0, 0, -1).finished();
  CameraPose pose;
  pose.cam_from_world =
      Eigen::AngleAxisd(-tilt_deg * M_PI / 180, Eigen::Vector3d::UnitX())
          .toRotationMatrix() *
      down;
  pose.center = center;
  return pose;
}

UrbanScene Scene() {
  Box2 extent;
  extent.min = Eigen::Vector2d(-200, -200);
  extent.max = Eigen::Vector2d(200, 260);
  UrbanSceneOptions o;
  o.ground_elevation = 10;
  return UrbanScene::Create(extent, o);
}

TEST(UrbanSceneTest, TerrainAndBuildingsAreConsistent) {
  const UrbanScene scene = Scene();
  ASSERT_GT(scene.buildings().size(), 10u);
  for (const Building& b : scene.buildings()) {
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (const auto& c : b.corners) centre += c / 4;
    EXPECT_TRUE(b.Contains(centre));
    EXPECT_FALSE(scene.IsOpenGround(centre, 0));
    // Walls reach below the terrain at every corner.
    for (const auto& c : b.corners) {
      EXPECT_LT(b.base_z, scene.TerrainHeight(c));
      EXPECT_GT(b.top_z, scene.TerrainHeight(c) + 5);
    }
  }
  // Terrain heights lie on the triangles (vertical rays hit them there).
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-150, 150);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d xy(u(rng), u(rng));
    const double z = scene.TerrainHeight(xy);
    bool on_triangle = false;
    for (const SceneTriangle& t : scene.triangles()) {
      if (t.kind != SurfaceKind::kGround) continue;
      const double d =
          t.normal.dot(Eigen::Vector3d(xy.x(), xy.y(), z) - t.v[0]);
      if (std::abs(d) > 1e-9) continue;
      // Inside the triangle's projection?
      auto side = [&](int a, int b) {
        const Eigen::Vector2d e = (t.v[b] - t.v[a]).head<2>();
        const Eigen::Vector2d p = xy - t.v[a].head<2>();
        return e.x() * p.y() - e.y() * p.x();
      };
      if (side(0, 1) >= -1e-9 && side(1, 2) >= -1e-9 && side(2, 0) >= -1e-9) {
        on_triangle = true;
        break;
      }
    }
    EXPECT_TRUE(on_triangle) << xy.transpose();
    EXPECT_NEAR(z, 10, 6.0 * 1.5);
  }
}

TEST(ProceduralTextureTest, BandLimitedAndDeterministic) {
  // The same point gives the same value; a huge footprint leaves the mean.
  EXPECT_EQ(BandLimitedNoise(3.7, -1.2, 16, 0.1, 5),
            BandLimitedNoise(3.7, -1.2, 16, 0.1, 5));
  EXPECT_EQ(BandLimitedNoise(3.7, -1.2, 16, 1000, 5), 0.0f);
  // Unresolved speckles fade to their mean: nearly constant.
  double lo = 1e9, hi = -1e9;
  for (double x = 0; x < 50; x += 0.37) {
    const float v = Speckles(x, 2.0 * x, 2.0, 100.0, 9);
    lo = std::min<double>(lo, v);
    hi = std::max<double>(hi, v);
  }
  EXPECT_LT(hi - lo, 0.5);
  EXPECT_GE(ValueNoise(0.3, 0.6, 1), -1.0f);
  EXPECT_LE(ValueNoise(0.3, 0.6, 1), 1.0f);
}

// Every rendered pixel's surface point projects back to that pixel's centre
// through the distorted camera (the renderer's geometry is exact).
TEST(SceneRendererTest, PixelsAndProjectionsAgree) {
  const UrbanScene scene = Scene();
  const SceneRenderer renderer(scene);
  const CameraIntrinsics k = Camera();
  const PixelRays rays = PixelRays::Compute(k);
  const CameraPose pose = LookDown(Eigen::Vector3d(0, -60, 130), 40);
  const RenderedImage r = renderer.Render(k, rays, pose, RenderOptions());
  ASSERT_EQ(r.image.cols, k.width);
  ASSERT_EQ(r.image.type(), CV_8UC3);
  int finite = 0;
  double worst = 0;
  for (int y = 0; y < k.height; y += 7) {
    for (int x = 0; x < k.width; x += 7) {
      const float z = r.depth.at<float>(y, x);
      if (!std::isfinite(z)) continue;
      ++finite;
      const Eigen::Vector3d ray =
          k.PixelToRay(Eigen::Vector2d(x + 0.5, y + 0.5));
      const Eigen::Vector3d world =
          pose.center + pose.WorldFromCam() * (z * ray);
      const Eigen::Vector2d back =
          k.ProjectToPixel(pose.cam_from_world * (world - pose.center));
      worst =
          std::max(worst, (back - Eigen::Vector2d(x + 0.5, y + 0.5)).norm());
    }
  }
  EXPECT_GT(finite, 2000);
  EXPECT_LT(worst, 1e-3);
  // The image has texture everywhere (no flat regions SIFT cannot use).
  cv::Scalar mean, stddev;
  cv::meanStdDev(r.image, mean, stddev);
  EXPECT_GT(stddev[1], 15.0);
}

// Möller-Trumbore: the ray parameter t of the hit of origin + t * dir with
// the triangle, or +inf. Independent of the renderer's rasteriser.
double RayTriangle(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                   const SceneTriangle& tri) {
  const Eigen::Vector3d e1 = tri.v[1] - tri.v[0], e2 = tri.v[2] - tri.v[0];
  const Eigen::Vector3d p = dir.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-12) return INFINITY;
  const Eigen::Vector3d s = origin - tri.v[0];
  const double u = s.dot(p) / det;
  if (u < 0 || u > 1) return INFINITY;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = dir.dot(q) / det;
  if (v < 0 || u + v > 1) return INFINITY;
  const double t = e2.dot(q) / det;
  return t > 1e-9 ? t : INFINITY;
}

// The nearest triangle the ray meets, or nullptr (sky); its t in *t.
const SceneTriangle* NearestHit(const UrbanScene& scene,
                                const Eigen::Vector3d& origin,
                                const Eigen::Vector3d& dir, double* t) {
  const SceneTriangle* hit = nullptr;
  *t = INFINITY;
  for (const SceneTriangle& tri : scene.triangles()) {
    const double ti = RayTriangle(origin, dir, tri);
    if (ti < *t) {
      *t = ti;
      hit = &tri;
    }
  }
  return hit;
}

// The depth buffer against a brute-force intersection of each sampled
// pixel's exact ray with every triangle of the scene (nearest hit's camera
// z; +inf where the ray meets nothing). Visibility is rasterised at one
// sample per pixel, so next to a silhouette a pixel may take the surface a
// neighbouring ray (within one pixel) meets: such a depth must be that
// surface's plane along the pixel's own ray; the other pixels must agree.
TEST(SceneRendererTest, DepthMatchesIndependentRayMeshIntersection) {
  const UrbanScene scene = Scene();
  const SceneRenderer renderer(scene);
  const CameraIntrinsics k = Camera(240, 160);
  const PixelRays rays = PixelRays::Compute(k);
  // Oblique enough to see walls, roofs, ground and sky.
  const CameraPose pose = LookDown(Eigen::Vector3d(0, -150, 90), 74);
  const RenderedImage r = renderer.Render(k, rays, pose, RenderOptions());
  auto dir_of = [&](double u, double v) {
    return Eigen::Vector3d(pose.WorldFromCam() *
                           k.PixelToRay(Eigen::Vector2d(u, v)));  // z = 1
  };
  int samples = 0, exact = 0, silhouette = 0, sky = 0, walls = 0;
  for (int y = 2; y < k.height; y += 6) {
    for (int x = 2; x < k.width; x += 6) {
      const Eigen::Vector3d dir = dir_of(x + 0.5, y + 0.5);
      double t = 0;
      const SceneTriangle* hit = NearestHit(scene, pose.center, dir, &t);
      const double depth = r.depth.at<float>(y, x);
      ++samples;
      sky += hit == nullptr;
      walls += hit && hit->kind == SurfaceKind::kWall;
      if (!hit ? !std::isfinite(depth) : std::abs(depth - t) < 1e-4 * t) {
        ++exact;
        continue;
      }
      // A silhouette: some ray within a pixel meets the surface the depth
      // belongs to (or the sky, for an infinite depth).
      bool explained = false;
      for (int dy = -1; dy <= 1 && !explained; ++dy) {
        for (int dx = -1; dx <= 1 && !explained; ++dx) {
          double tn = 0;
          const SceneTriangle* n = NearestHit(
              scene, pose.center, dir_of(x + 0.5 + dx, y + 0.5 + dy), &tn);
          if (!n) {
            explained = !std::isfinite(depth);
            continue;
          }
          const double plane_t =
              n->normal.dot(n->v[0] - pose.center) / n->normal.dot(dir);
          explained = std::abs(depth - plane_t) < 1e-4 * plane_t;
        }
      }
      silhouette += explained;
      if (!explained) {
        std::printf(
            "pixel %d,%d: depth %.3f, the ray meets the scene at %.3f\n", x, y,
            depth, t);
      }
    }
  }
  std::printf("%d samples: %d exact, %d silhouette, %d sky, %d walls\n",
              samples, exact, silhouette, sky, walls);
  EXPECT_GT(walls, 100);  // facades, roofs, ground and sky are all seen
  EXPECT_GT(sky, 100);
  EXPECT_GE(exact, 0.95 * samples) << silhouette << " silhouette pixels";
  // A sub-pixel sliver (a far roof seen edge-on) may cover no raster sample
  // and leave the surface behind it: at most 1 % of the pixels.
  EXPECT_LE(samples - exact - silhouette, 0.01 * samples);
}

TEST(SceneRendererTest, VisiblePixelSeesOcclusion) {
  const UrbanScene scene = Scene();
  const SceneRenderer renderer(scene);
  const CameraIntrinsics k = Camera();
  const PixelRays rays = PixelRays::Compute(k);
  const CameraPose pose = LookDown(Eigen::Vector3d(0, 0, 140), 0);
  const RenderedImage r = renderer.Render(k, rays, pose, RenderOptions());
  int roofs = 0, hidden = 0;
  for (const Building& b : scene.buildings()) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& corner : b.corners) c += corner / 4;
    const Eigen::Vector3d roof(c.x(), c.y(), b.top_z);
    const Eigen::Vector3d ground(c.x(), c.y(), scene.TerrainHeight(c));
    const auto seen_roof = SceneRenderer::VisiblePixel(k, pose, r.depth, roof);
    if (!seen_roof) continue;
    ++roofs;
    // The ground under the roof is hidden by it.
    hidden += !SceneRenderer::VisiblePixel(k, pose, r.depth, ground);
  }
  EXPECT_GT(roofs, 3);
  EXPECT_EQ(hidden, roofs);
}

// A rolling-shutter image's row y is the global-shutter image rendered from
// the pose at the row's time (visibility aside, which comes from the middle
// row's buffer: pixels at occlusion edges may differ).
TEST(SceneRendererTest, ARollingShutterRowIsTheViewFromThePoseAtItsTime) {
  const UrbanScene scene = Scene();
  const SceneRenderer renderer(scene);
  const CameraIntrinsics k = Camera();
  const PixelRays rays = PixelRays::Compute(k);
  const CameraPose pose = LookDown(Eigen::Vector3d(0, -40, 120), 30);
  ShutterMotion shutter;
  shutter.readout_s = 0.05;
  shutter.motion = {0.3, -0.2, 0.4, 15, -4, 2};
  const RenderedImage rolling =
      renderer.Render(k, rays, pose, RenderOptions(), shutter);
  const RenderedImage still = renderer.Render(k, rays, pose, RenderOptions());
  for (const int y : {0, 101, 250, k.height - 1}) {
    CameraPose at_row;
    Eigen::Vector3d t;
    CamFromWorldAtTime(pose.cam_from_world,
                       -(pose.cam_from_world * pose.center), shutter.motion,
                       RowTime(y + 0.5, k.height, 0.05), &at_row.cam_from_world,
                       &t);
    at_row.center = -(at_row.cam_from_world.transpose() * t);
    const RenderedImage view =
        renderer.Render(k, rays, at_row, RenderOptions());
    // Pixels at a triangle's edge may take its neighbour's plane, a grey
    // level or two off; at an occlusion edge, which moves by the parallax of
    // the centre's motion (a fraction of a pixel here), another surface.
    int same = 0, close = 0, moved = 0;
    for (int x = 0; x < k.width; ++x) {
      const cv::Vec3b a = rolling.image.at<cv::Vec3b>(y, x);
      const cv::Vec3b b = view.image.at<cv::Vec3b>(y, x);
      same += a == b;
      close += cv::norm(cv::Vec3i(a) - cv::Vec3i(b), cv::NORM_INF) <= 4;
      moved += a != still.image.at<cv::Vec3b>(y, x);
    }
    EXPECT_GE(same, 0.9 * k.width) << "row " << y;
    EXPECT_GE(close, 0.97 * k.width) << "row " << y;
    // Away from the middle the rows moved (the middle row's time is 0.5 row).
    if (std::abs(y - k.height / 2) > 50) {
      EXPECT_GT(moved, k.width / 4) << y;
    }
  }
}

TEST(SceneRendererTest, VisiblePixelOfARollingShutterImageIsReadAtItsRow) {
  const UrbanScene scene = Scene();
  const SceneRenderer renderer(scene);
  const CameraIntrinsics k = Camera();
  const PixelRays rays = PixelRays::Compute(k);
  const CameraPose pose = LookDown(Eigen::Vector3d(0, 0, 140), 0);
  ShutterMotion shutter;
  shutter.readout_s = 0.04;
  shutter.motion = {-0.2, 0.3, 0.1, 12, 3, 0};
  const RenderedImage r =
      renderer.Render(k, rays, pose, RenderOptions(), shutter);
  int seen = 0;
  for (const Building& b : scene.buildings()) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& corner : b.corners) c += corner / 4;
    const Eigen::Vector3d roof(c.x(), c.y(), b.top_z);
    const auto pixel =
        SceneRenderer::VisiblePixel(k, pose, r.depth, roof, 0.01, shutter);
    if (!pixel) continue;
    ++seen;
    // The ray through the pixel from the pose of its row meets the roof.
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    CamFromWorldAtTime(pose.cam_from_world,
                       -(pose.cam_from_world * pose.center), shutter.motion,
                       RowTime(pixel->y(), k.height, 0.04), &R, &t);
    const Eigen::Vector3d x = R * roof + t;
    EXPECT_LT((k.ProjectToPixel(x) - *pixel).norm(), 1e-6);
    // Where a global shutter would put it is pixels away.
    const Eigen::Vector2d still =
        k.ProjectToPixel(pose.cam_from_world * (roof - pose.center));
    if (std::abs(pixel->y() - k.height / 2.0) > 60) {
      EXPECT_GT((still - *pixel).norm(), 1.0);
    }
  }
  EXPECT_GT(seen, 3);
}

// SIFT matches between a nadir and an oblique view satisfy the true
// epipolar geometry: the renderer gives real multi-view data.
TEST(SceneRendererTest, SiftMatchesFollowTheTrueEpipolarGeometry) {
  const UrbanScene scene = Scene();
  const SceneRenderer renderer(scene);
  const CameraIntrinsics k = Camera(640, 480);
  const PixelRays rays = PixelRays::Compute(k);
  const CameraPose a = LookDown(Eigen::Vector3d(0, 0, 120), 0);
  const CameraPose b = LookDown(Eigen::Vector3d(15, -80, 120), 35);
  RenderOptions look;
  look.noise_sigma = 1.5f;
  const RenderedImage ia = renderer.Render(k, rays, a, look);
  look.gain = 1.2f;
  look.noise_seed = 2;
  const RenderedImage ib = renderer.Render(k, rays, b, look);
  cv::Mat ga, gb;
  cv::cvtColor(ia.image, ga, cv::COLOR_BGR2GRAY);
  cv::cvtColor(ib.image, gb, cv::COLOR_BGR2GRAY);
  const auto sift = FeatureExtractor::Create(SiftExtractionOptions());
  FeatureKeypoints ka, kb;
  FeatureDescriptors da, db;
  sift->Extract(ga, &ka, &da);
  sift->Extract(gb, &kb, &db);
  ASSERT_GT(ka.size(), 500u);
  ASSERT_GT(kb.size(), 500u);
  const auto matcher = FeatureMatcher::Create(MatchingOptions());
  const FeatureMatches matches = matcher->Match(da, db);
  ASSERT_GT(matches.size(), 100u);
  // Distance of b's point to the epipolar line of a's point (pixels, after
  // removing distortion), from the true relative pose.
  const Eigen::Matrix3d R = b.cam_from_world * a.WorldFromCam();
  const Eigen::Vector3d t = b.cam_from_world * (a.center - b.center);
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  const Eigen::Matrix3d E = tx * R;
  int good = 0;
  for (const FeatureMatch& m : matches) {
    const Eigen::Vector3d xa =
        k.PixelToRay(Eigen::Vector2d(ka[m.idx1].x, ka[m.idx1].y));
    const Eigen::Vector3d xb =
        k.PixelToRay(Eigen::Vector2d(kb[m.idx2].x, kb[m.idx2].y));
    const Eigen::Vector3d line = E * xa;
    const double d = std::abs(xb.dot(line)) / line.head<2>().norm();
    good += d * k.focal_px < 1.5;
  }
  EXPECT_GT(good, 0.9 * matches.size())
      << good << " of " << matches.size() << " on their epipolar lines";
}

}  // namespace
}  // namespace obsfm
