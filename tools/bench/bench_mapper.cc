// A synthetic oblique block with ground truth as a COLMAP database, for
// comparing mappers on the same verified matches (tools/bench/
// mapper_vs_colmap.sh):
//   obsfm_bench_mapper --out DIR [--strips N] [--exposures N] [--outliers R]
//                      [--pairs-per-image K]
// writes DIR/database.db (cameras with the priors, images with GNSS priors,
// keypoints, matches and two-view geometries), DIR/colmap.db (the same with
// SIMPLE_RADIAL cameras) and DIR/truth/ (the true cameras and poses as a
// COLMAP text model).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <filesystem>

#include "obsfm/io/colmap_model.h"
#include "obsfm/io/database.h"
#include "obsfm/testing/synthetic_scene.h"

int main(int argc, char** argv) {
  using namespace obsfm;
  CLI::App app("synthetic oblique block as a COLMAP database");
  std::string out;
  SyntheticSceneOptions options;
  app.add_option("--out", out, "output folder")->required();
  app.add_option("--strips", options.strips)->capture_default_str();
  app.add_option("--exposures", options.exposures_per_strip)
      ->capture_default_str();
  app.add_option("--points", options.num_points)->capture_default_str();
  app.add_option("--seed", options.seed)->capture_default_str();
  app.add_option("--outliers", options.outlier_ratio,
                 "share of every pair's matches replaced by wrong ones")
      ->capture_default_str();
  app.add_option("--noise", options.pixel_noise, "pixel noise sigma")
      ->capture_default_str();
  app.add_option("--k1", options.k1, "true radial distortion")
      ->capture_default_str();
  app.add_option("--k2", options.k2)->capture_default_str();
  app.add_option("--focal-prior-error", options.focal_prior_error,
                 "share by which the prior focal length is off")
      ->capture_default_str();
  app.add_option("--attitude-sigma", options.attitude_sigma_deg,
                 "attitude prior noise, degrees each axis (IMU and mount)")
      ->capture_default_str();
  app.add_option("--gnss-sigma", options.gnss_sigma_m,
                 "GNSS prior noise, metres each axis")
      ->capture_default_str();
  app.add_option("--pairs-per-image", options.pairs_per_image,
                 "keep each image's K strongest pairs (0: every pair with 20 "
                 "shared points)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    const SyntheticScene scene = MakeSyntheticScene(options);
    std::filesystem::create_directories(out);
    // database.db with obsfm's FULL_OPENCV cameras; colmap.db the same with
    // COLMAP's default SIMPLE_RADIAL (f, cx, cy, k), as COLMAP's own
    // extraction would create them.
    auto write = [&](const std::string& db_path, bool simple_radial) {
      std::filesystem::remove(db_path);
      Database db = Database::Open(db_path);
      DatabaseTransaction transaction(db);
      for (const auto& [id, camera] : scene.input.scene.cameras) {
        DbCamera c;
        const CameraIntrinsics& k = camera.intrinsics;
        c.width = k.width;
        c.height = k.height;
        if (simple_radial) {
          c.model = static_cast<int>(CameraModelId::kSimpleRadial);
          c.params = {k.focal_px, k.cx, k.cy, k.k1};
        } else {
          c.params = {k.focal_px, k.focal_px, k.cx, k.cy, k.k1, k.k2,
                      k.p1,       k.p2,       k.k3, 0,    0,    0};
        }
        c.prior_focal_length = true;
        if (db.WriteCamera(c) != id) throw std::runtime_error("camera ids");
      }
      for (const auto& [id, image] : scene.input.scene.images) {
        DbImage d;
        d.name = image.name;
        d.camera_id = image.camera_id;
        if (image.prior_center) d.prior_t = *image.prior_center;
        if (image.prior_rotation) {
          const Eigen::Quaterniond& q = *image.prior_rotation;
          d.prior_q = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
        }
        if (db.WriteImage(d) != id) throw std::runtime_error("image ids");
        FeatureKeypoints keypoints;
        for (const Eigen::Vector2d& p : image.points2D) {
          keypoints.push_back(FeatureKeypoint::FromScaleOrientation(
              float(p.x()), float(p.y()), 2.0f, 0.0f));
        }
        db.WriteKeypoints(id, keypoints);
      }
      for (const VerifiedPair& pair : scene.input.pairs) {
        db.WriteMatches(pair.image_id1, pair.image_id2, pair.inlier_matches);
        TwoViewGeometry g;
        g.config = pair.config;
        g.inlier_matches = pair.inlier_matches;
        db.WriteTwoViewGeometry(pair.image_id1, pair.image_id2, g);
      }
      transaction.Commit();
    };
    const std::string db_path = out + "/database.db";
    write(db_path, false);
    write(out + "/colmap.db", true);

    Reconstruction truth;
    for (const auto& [id, k] : scene.true_cameras) {
      SfmCamera camera;
      camera.camera_id = id;
      camera.intrinsics = k;
      camera.prior = k;
      camera.focal_known = true;
      truth.cameras[id] = camera;
    }
    for (const auto& [id, pose] : scene.true_cam_from_world) {
      SfmImage image = scene.input.scene.images.at(id);
      image.cam_from_world = pose;
      image.registered = true;
      std::fill(image.point3D_ids.begin(), image.point3D_ids.end(), -1);
      truth.images[id] = std::move(image);
    }
    WriteColmapTextModel(truth, out + "/truth");
    fmt::print("{} images, {} pairs -> {}\n", scene.input.scene.images.size(),
               scene.input.pairs.size(), db_path);
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
