#include "obsfm/testing/synthetic_scene.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <stdexcept>

#include "obsfm/sfm/estimators/triangulation.h"
#include "obsfm/sfm/model_comparison.h"

namespace obsfm {
namespace {

// Nadir camera in ENU: x east, y south (image down), z down.
Eigen::Matrix3d NadirWorldFromCam() {
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(1, 0, 0);
  r.col(1) = Eigen::Vector3d(0, -1, 0);
  r.col(2) = Eigen::Vector3d(0, 0, -1);
  return r;
}

// SyntheticSceneOptions::pairs_per_image.
std::vector<VerifiedPair> StrongestPairs(const std::vector<VerifiedPair>& pairs,
                                         int k) {
  if (k <= 0) return pairs;
  std::map<int64_t, std::vector<std::pair<size_t, size_t>>> by_image;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const size_t n = pairs[i].inlier_matches.size();
    by_image[pairs[i].image_id1].push_back({n, i});
    by_image[pairs[i].image_id2].push_back({n, i});
  }
  std::set<size_t> keep;
  for (auto& [image, list] : by_image) {
    std::sort(list.rbegin(), list.rend());
    for (size_t j = 0; j < list.size() && j < static_cast<size_t>(k); ++j) {
      keep.insert(list[j].second);
    }
  }
  std::vector<VerifiedPair> kept;
  for (const size_t i : keep) kept.push_back(pairs[i]);
  return kept;
}

}  // namespace

void SyntheticSceneOptions::Check() const {
  if (strips < 1 || exposures_per_strip < 1 || width < 16 || height < 16 ||
      num_points < 1 || min_shared_points < 0 || pairs_per_image < 0) {
    throw std::invalid_argument(
        "synthetic scene: strips, exposures, points >= 1, images >= 16 px");
  }
  if (!(flying_height_m > 0) || !(focal_px > 0) || !(pixel_noise >= 0) ||
      !(outlier_ratio >= 0 && outlier_ratio < 1) || !(gnss_sigma_m >= 0) ||
      !(attitude_sigma_deg >= 0)) {
    throw std::invalid_argument(
        "synthetic scene: height and focal > 0, noise >= 0, outlier_ratio in "
        "[0, 1)");
  }
}

namespace {

// The scene's random draws, in one order: the generators and the normal
// distributions (which keep a second value between calls) are shared by
// every step, so a scene depends on its seed only.
struct Draws {
  explicit Draws(unsigned seed) : rng(seed), attitude_rng(seed * 7919u + 13u) {}
  std::mt19937 rng;
  std::normal_distribution<double> gauss{0, 1};
  std::uniform_real_distribution<double> unit{0, 1};
  // A generator of its own for the attitude priors: the other streams'
  // draws do not depend on them.
  std::mt19937 attitude_rng;
  std::normal_distribution<double> attitude_gauss{0, 1};
};

// The cameras (true intrinsics, and the priors the mapper starts from);
// returns each camera's mount in the rig.
std::vector<Eigen::Matrix3d> AddRig(const SyntheticSceneOptions& o,
                                    SyntheticScene* scene_out) {
  SyntheticScene& scene = *scene_out;
  // Rig: nadir, forward, backward, left, right (tilted 45 deg about the
  // camera's x or y axis).
  const double tilt = M_PI / 4;
  std::vector<Eigen::Matrix3d> mounts = {Eigen::Matrix3d::Identity()};
  if (o.oblique_rig) {
    mounts.push_back(
        Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).matrix());
    mounts.push_back(
        Eigen::AngleAxisd(-tilt, Eigen::Vector3d::UnitX()).matrix());
    mounts.push_back(
        Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()).matrix());
    mounts.push_back(
        Eigen::AngleAxisd(-tilt, Eigen::Vector3d::UnitY()).matrix());
  }
  for (size_t c = 0; c < mounts.size(); ++c) {
    CameraIntrinsics truth;
    truth.width = o.width;
    truth.height = o.height;
    truth.focal_px = o.focal_px;
    truth.cx = o.width / 2.0;
    truth.cy = o.height / 2.0;
    truth.k1 = o.k1;
    truth.k2 = o.k2;
    const int64_t id = static_cast<int64_t>(c) + 1;
    scene.true_cameras[id] = truth;
    SfmCamera prior;
    prior.camera_id = id;
    prior.intrinsics = truth;
    prior.intrinsics.focal_px *= 1.0 + o.focal_prior_error;
    prior.intrinsics.k1 = prior.intrinsics.k2 = 0;
    prior.prior = prior.intrinsics;
    prior.focal_known = true;
    scene.input.scene.cameras[id] = prior;
  }
  return mounts;
}

// Terrain with relief and box buildings: the points, on the ground and on
// the walls.
std::vector<Eigen::Vector3d> ScenePoints(const SyntheticSceneOptions& o,
                                         Draws& draws,
                                         SyntheticScene* scene_out) {
  SyntheticScene& scene = *scene_out;
  std::mt19937& rng = draws.rng;
  std::uniform_real_distribution<double>& unit = draws.unit;
  const double length = (o.exposures_per_strip - 1) * o.along_spacing_m;
  const double width = (o.strips - 1) * o.across_spacing_m;
  const double margin = o.flying_height_m * 1.2;
  auto ground = [&](double x, double y) {
    return 6.0 * std::sin(x / 37.0) * std::cos(y / 23.0) + 0.02 * x;
  };
  struct Box {
    double x0, y0, x1, y1, h;
  };
  std::vector<Box> boxes;
  for (int b = 0; b < 6; ++b) {
    const double x = -margin / 2 + unit(rng) * (length + margin);
    const double y = -margin / 2 + unit(rng) * (width + margin);
    boxes.push_back({x, y, x + 12 + 10 * unit(rng), y + 10 + 10 * unit(rng),
                     10 + 15 * unit(rng)});
  }
  std::vector<Eigen::Vector3d> points;
  while (points.size() < static_cast<size_t>(o.num_points)) {
    if (unit(rng) < 0.25) {
      // A wall of a box.
      const Box& b = boxes[rng() % boxes.size()];
      const double s = unit(rng), z = unit(rng) * b.h;
      const double base = ground(b.x0, b.y0);
      switch (rng() % 4) {
        case 0:
          points.emplace_back(b.x0 + s * (b.x1 - b.x0), b.y0, base + z);
          break;
        case 1:
          points.emplace_back(b.x0 + s * (b.x1 - b.x0), b.y1, base + z);
          break;
        case 2:
          points.emplace_back(b.x0, b.y0 + s * (b.y1 - b.y0), base + z);
          break;
        default:
          points.emplace_back(b.x1, b.y0 + s * (b.y1 - b.y0), base + z);
      }
    } else {
      const double x = -margin + unit(rng) * (length + 2 * margin);
      const double y = -margin + unit(rng) * (width + 2 * margin);
      points.emplace_back(x, y, ground(x, y));
      scene.ground_points.push_back(points.back());
    }
  }
  scene.block_min = {0, 0};
  scene.block_max = {length, width};

  return points;
}

// Which feature of each image sees which point: image -> point -> feature.
using PointsSeen = std::map<int64_t, std::map<size_t, uint32_t>>;

// The exposures of the serpentine flight, each image's priors and its
// noisy projections of the points.
PointsSeen AddExposures(const SyntheticSceneOptions& o,
                        const std::vector<Eigen::Matrix3d>& mounts,
                        const std::vector<Eigen::Vector3d>& points,
                        Draws& draws, SyntheticScene* scene_out) {
  SyntheticScene& scene = *scene_out;
  std::mt19937& rng = draws.rng;
  std::normal_distribution<double>& gauss = draws.gauss;
  std::mt19937& attitude_rng = draws.attitude_rng;
  std::normal_distribution<double>& attitude_gauss = draws.attitude_gauss;
  const double length = (o.exposures_per_strip - 1) * o.along_spacing_m;
  int64_t image_id = 1;
  PointsSeen seen;
  for (int s = 0; s < o.strips; ++s) {
    for (int e = 0; e < o.exposures_per_strip; ++e) {
      const double heading = s % 2 ? M_PI : 0.0;  // serpentine
      const double x =
          s % 2 ? length - e * o.along_spacing_m : e * o.along_spacing_m;
      const Eigen::Vector3d center(x, s * o.across_spacing_m,
                                   o.flying_height_m);
      const Eigen::Matrix3d platform =
          Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).matrix();
      for (size_t c = 0; c < mounts.size(); ++c, ++image_id) {
        const Eigen::Matrix3d world_from_cam =
            platform * NadirWorldFromCam() * mounts[c];
        Rigid3d cam_from_world;
        cam_from_world.rotation =
            Eigen::Quaterniond(world_from_cam.transpose());
        cam_from_world.translation = -(world_from_cam.transpose() * center);
        scene.true_cam_from_world[image_id] = cam_from_world;
        SfmImage image;
        image.image_id = image_id;
        image.name = fmt::format("s{}_e{}_c{}.jpg", s, e, c);
        image.camera_id = static_cast<int64_t>(c) + 1;
        image.prior_center =
            center + o.gnss_sigma_m *
                         Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
        image.prior_sigma = Eigen::Vector3d::Constant(o.gnss_sigma_m);
        {
          // From the attitude generator: the other draws do not depend on
          // the attitude noise.
          const Eigen::Vector3d v =
              o.attitude_sigma_deg * M_PI / 180 *
              Eigen::Vector3d(attitude_gauss(attitude_rng),
                              attitude_gauss(attitude_rng),
                              attitude_gauss(attitude_rng));
          const Eigen::Quaterniond noise =
              v.norm() > 0 ? Eigen::Quaterniond(
                                 Eigen::AngleAxisd(v.norm(), v.normalized()))
                           : Eigen::Quaterniond::Identity();
          image.prior_rotation = noise * cam_from_world.rotation;
        }
        const CameraIntrinsics& camera = scene.true_cameras[image.camera_id];
        for (size_t p = 0; p < points.size(); ++p) {
          const Eigen::Vector3d xc = cam_from_world * points[p];
          if (xc.z() <= 1) continue;
          const Eigen::Vector2d px = camera.ProjectToPixel(xc);
          if (px.x() < 0 || px.y() < 0 || px.x() >= o.width ||
              px.y() >= o.height) {
            continue;
          }
          seen[image_id][p] = static_cast<uint32_t>(image.points2D.size());
          image.points2D.push_back(
              px + o.pixel_noise * Eigen::Vector2d(gauss(rng), gauss(rng)));
        }
        image.point3D_ids.assign(image.points2D.size(), -1);
        scene.input.scene.images[image_id] = std::move(image);
      }
    }
  }

  return seen;
}

std::map<int64_t, size_t> NumFeatures(const SyntheticScene& scene) {
  std::map<int64_t, size_t> num_features;
  for (const auto& [id, image] : scene.input.scene.images) {
    num_features[id] = image.points2D.size();
  }
  return num_features;
}

// Pairs: the shared points, a share of them replaced by wrong matches.
void AddPairs(const SyntheticSceneOptions& o, const PointsSeen& seen,
              size_t num_points, Draws& draws, SyntheticScene* scene_out) {
  SyntheticScene& scene = *scene_out;
  std::mt19937& rng = draws.rng;
  std::uniform_real_distribution<double>& unit = draws.unit;
  const std::map<int64_t, size_t> num_features = NumFeatures(scene);
  // Who sees each point, so that only pairs sharing points are visited
  // (all image pairs took most of an hour at 5000 images). Pairs come out
  // ordered by (image_id1, image_id2), matches by point, as the draws of
  // the wrong matches need.
  std::vector<std::vector<std::pair<int64_t, uint32_t>>> observers(num_points);
  for (const auto& [id, features] : seen) {
    for (const auto& [p, feature] : features) {
      observers[p].push_back({id, feature});
    }
  }
  for (const auto& [id1, features1] : seen) {
    std::map<int64_t, std::vector<FeatureMatch>> shared;
    for (const auto& [p, feature1] : features1) {
      for (const auto& [id2, feature2] : observers[p]) {
        if (id2 > id1) shared[id2].push_back({feature1, feature2});
      }
    }
    for (auto& [id2, matches] : shared) {
      if (matches.size() < static_cast<size_t>(o.min_shared_points)) continue;
      VerifiedPair pair;
      pair.image_id1 = id1;
      pair.image_id2 = id2;
      pair.config = TwoViewConfig::kCalibrated;
      pair.inlier_matches = std::move(matches);
      const uint32_t n2 = static_cast<uint32_t>(num_features.at(id2));
      for (FeatureMatch& m : pair.inlier_matches) {
        if (unit(rng) < o.outlier_ratio) m.idx2 = rng() % n2;
      }
      scene.input.pairs.push_back(std::move(pair));
    }
  }
}

}  // namespace

SyntheticScene MakeSyntheticScene(const SyntheticSceneOptions& o) {
  o.Check();
  SyntheticScene scene;
  Draws draws(o.seed);
  const std::vector<Eigen::Matrix3d> mounts = AddRig(o, &scene);
  const std::vector<Eigen::Vector3d> points = ScenePoints(o, draws, &scene);
  const PointsSeen seen = AddExposures(o, mounts, points, draws, &scene);
  AddPairs(o, seen, points.size(), draws, &scene);
  scene.input.pairs = StrongestPairs(scene.input.pairs, o.pairs_per_image);
  scene.input.tracks = BuildTracks(NumFeatures(scene), scene.input.pairs);
  return scene;
}

std::vector<GroundControlPoint> MakeSyntheticGcps(const SyntheticScene& scene,
                                                  int num_control,
                                                  int num_check,
                                                  double pixel_noise,
                                                  unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0, 1);
  std::vector<GroundControlPoint> gcps;
  for (const Eigen::Vector3d& x : scene.ground_points) {
    if (static_cast<int>(gcps.size()) == num_control + num_check) break;
    if (x.x() < scene.block_min.x() || x.y() < scene.block_min.y() ||
        x.x() > scene.block_max.x() || x.y() > scene.block_max.y()) {
      continue;
    }
    GroundControlPoint g;
    g.known = x;
    for (const auto& [id, pose] : scene.true_cam_from_world) {
      const SfmImage& image = scene.input.scene.images.at(id);
      const CameraIntrinsics& camera = scene.true_cameras.at(image.camera_id);
      const Eigen::Vector3d xc = pose * x;
      if (xc.z() <= 1) continue;
      const Eigen::Vector2d px = camera.ProjectToPixel(xc);
      if (px.x() < 0 || px.y() < 0 || px.x() >= camera.width ||
          px.y() >= camera.height) {
        continue;
      }
      g.observations.push_back(
          {id, px + pixel_noise * Eigen::Vector2d(gauss(rng), gauss(rng))});
    }
    if (g.observations.size() < 3) continue;
    const int index = static_cast<int>(gcps.size());
    g.check = index >= num_control;
    g.name = (g.check ? "check" : "gcp") + std::to_string(index);
    g.line = index + 2;
    gcps.push_back(std::move(g));
  }
  return gcps;
}

Reconstruction ModelAtTruth(const SyntheticScene& scene,
                            size_t min_track_length) {
  Reconstruction rec = scene.input.scene;
  for (auto& [id, camera] : rec.cameras) {
    camera.intrinsics = scene.true_cameras.at(id);
  }
  for (auto& [id, image] : rec.images) {
    image.registered = true;
    image.cam_from_world = scene.true_cam_from_world.at(id);
  }
  const TriangulationOptions options;
  for (const auto& track : scene.input.tracks.tracks) {
    if (track.size() < min_track_length) continue;
    const auto made = TriangulateTrack(rec, track, options);
    if (made) rec.AddPoint(made->xyz, made->inliers);
  }
  return rec;
}

void AddImageWithoutPairs(SyntheticScene* scene, int64_t image_id,
                          const std::string& name) {
  SfmImage image;
  image.image_id = image_id;
  image.name = name;
  image.camera_id = 1;
  scene->input.scene.images[image_id] = image;
  scene->input.tracks.feature_track[image_id] = {};
}

PoseErrors ErrorsAgainstTruth(const Reconstruction& rec,
                              const SyntheticScene& scene, bool align) {
  std::map<std::string, PoseSample> truth;
  for (const int64_t id : rec.RegisteredImageIds()) {
    const Rigid3d& pose = scene.true_cam_from_world.at(id);
    truth[rec.images.at(id).name] = {pose.rotation, pose.Inverse().translation};
  }
  const PoseComparison c = ComparePoses(truth, PoseSamplesOf(rec), align);
  return {c.position_rmse, c.rotation_rmse_deg};
}

}  // namespace obsfm
