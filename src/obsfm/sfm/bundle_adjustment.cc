#include "obsfm/sfm/bundle_adjustment.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <fmt/format.h>

#include <array>
#include <map>
#include <stdexcept>
#include <unordered_set>

#include "obsfm/util/threading.h"
#include "obsfm/util/timer.h"

namespace obsfm {
namespace {

// Pixel residual of one observation: camera[8], cam_from_world rotation
// (w, x, y, z) and translation, point.
struct ReprojectionCost {
  explicit ReprojectionCost(const Eigen::Vector2d& observed)
      : observed(observed) {}
  template <typename T>
  bool operator()(const T* camera, const T* rotation, const T* translation,
                  const T* point, T* residual) const {
    T x[3];
    ceres::QuaternionRotatePoint(rotation, point, x);
    x[0] += translation[0];
    x[1] += translation[1];
    x[2] += translation[2];
    if (x[2] <= T(1e-12)) {
      residual[0] = residual[1] = T(1e6);
      return true;
    }
    T pixel[2];
    ProjectWithParams(camera, x, pixel);
    residual[0] = pixel[0] - T(observed.x());
    residual[1] = pixel[1] - T(observed.y());
    return true;
  }
  Eigen::Vector2d observed;
};

// ReprojectionCost with the intrinsics held as constants: the derivatives
// then carry 10 instead of 18 parameters (local BA, fixed calibration).
struct FixedCameraReprojectionCost {
  FixedCameraReprojectionCost(
      const Eigen::Vector2d& observed,
      const std::array<double, kNumCameraParams>& camera)
      : cost(observed), camera(camera) {}
  template <typename T>
  bool operator()(const T* rotation, const T* translation, const T* point,
                  T* residual) const {
    T params[kNumCameraParams];
    for (int k = 0; k < kNumCameraParams; ++k) params[k] = T(camera[k]);
    return cost(params, rotation, translation, point, residual);
  }
  ReprojectionCost cost;
  std::array<double, kNumCameraParams> camera;
};

// With the pose held as well: only the point is optimised (3 parameters in
// the derivatives); the observations of a local BA's points in the images
// outside it.
struct FixedPoseReprojectionCost {
  FixedPoseReprojectionCost(const Eigen::Vector2d& observed,
                            const std::array<double, kNumCameraParams>& camera,
                            const Rigid3d& cam_from_world)
      : cost(observed), camera(camera) {
    rotation = {cam_from_world.rotation.w(), cam_from_world.rotation.x(),
                cam_from_world.rotation.y(), cam_from_world.rotation.z()};
    translation = {cam_from_world.translation.x(),
                   cam_from_world.translation.y(),
                   cam_from_world.translation.z()};
  }
  template <typename T>
  bool operator()(const T* point, T* residual) const {
    T params[kNumCameraParams], r[4], t[3];
    for (int k = 0; k < kNumCameraParams; ++k) params[k] = T(camera[k]);
    for (int k = 0; k < 4; ++k) r[k] = T(rotation[k]);
    for (int k = 0; k < 3; ++k) t[k] = T(translation[k]);
    return cost(params, r, t, point, residual);
  }
  ReprojectionCost cost;
  std::array<double, kNumCameraParams> camera;
  std::array<double, 4> rotation;
  std::array<double, 3> translation;
};

// Camera centre -R^T t against its GNSS prior, in sigmas.
struct PositionPriorCost {
  PositionPriorCost(const Eigen::Vector3d& prior, const Eigen::Vector3d& sigma)
      : prior(prior), sigma(sigma) {}
  template <typename T>
  bool operator()(const T* rotation, const T* translation, T* residual) const {
    const T inverse[4] = {rotation[0], -rotation[1], -rotation[2],
                          -rotation[3]};
    T center[3];
    ceres::QuaternionRotatePoint(inverse, translation, center);
    for (int k = 0; k < 3; ++k) {
      residual[k] = (-center[k] - T(prior[k])) / T(sigma[k]);
    }
    return true;
  }
  Eigen::Vector3d prior, sigma;
};

// cam_from_world = cam_from_rig * rig_from_world, on any scalar type.
template <typename T>
void ComposeRig(const T* rig_rotation, const T* rig_translation,
                const T* cam_rotation, const T* cam_translation, T* rotation,
                T* translation) {
  ceres::QuaternionProduct(cam_rotation, rig_rotation, rotation);
  ceres::QuaternionRotatePoint(cam_rotation, rig_translation, translation);
  for (int k = 0; k < 3; ++k) translation[k] += cam_translation[k];
}

// ReprojectionCost through a rig.
struct RigReprojectionCost {
  explicit RigReprojectionCost(const Eigen::Vector2d& observed)
      : cost(observed) {}
  template <typename T>
  bool operator()(const T* camera, const T* rig_rotation,
                  const T* rig_translation, const T* cam_rotation,
                  const T* cam_translation, const T* point, T* residual) const {
    T rotation[4], translation[3];
    ComposeRig(rig_rotation, rig_translation, cam_rotation, cam_translation,
               rotation, translation);
    return cost(camera, rotation, translation, point, residual);
  }
  ReprojectionCost cost;
};

// PositionPriorCost through a rig.
struct RigPositionPriorCost {
  RigPositionPriorCost(const Eigen::Vector3d& prior,
                       const Eigen::Vector3d& sigma)
      : cost(prior, sigma) {}
  template <typename T>
  bool operator()(const T* rig_rotation, const T* rig_translation,
                  const T* cam_rotation, const T* cam_translation,
                  T* residual) const {
    T rotation[4], translation[3];
    ComposeRig(rig_rotation, rig_translation, cam_rotation, cam_translation,
               rotation, translation);
    return cost(rotation, translation, residual);
  }
  PositionPriorCost cost;
};

// A point against its surveyed position, in sigmas.
struct PointPriorCost {
  PointPriorCost(const Eigen::Vector3d& known, const Eigen::Vector3d& sigma)
      : known(known), sigma(sigma) {}
  template <typename T>
  bool operator()(const T* xyz, T* residual) const {
    for (int k = 0; k < 3; ++k) {
      residual[k] = (xyz[k] - T(known[k])) / T(sigma[k]);
    }
    return true;
  }
  Eigen::Vector3d known, sigma;
};

// Relative deviation of the focal length from its prior, in sigmas.
struct FocalPriorCost {
  FocalPriorCost(double prior, double sigma) : prior(prior), sigma(sigma) {}
  template <typename T>
  bool operator()(const T* camera, T* residual) const {
    residual[0] = (camera[kFocal] - T(prior)) / T(sigma * prior);
    return true;
  }
  double prior, sigma;
};

struct PoseBlock {
  std::array<double, 4> rotation;  // w, x, y, z
  std::array<double, 3> translation;

  static PoseBlock From(const Rigid3d& t) {
    return {{t.rotation.w(), t.rotation.x(), t.rotation.y(), t.rotation.z()},
            {t.translation.x(), t.translation.y(), t.translation.z()}};
  }
  Rigid3d ToRigid() const {
    return {
        Eigen::Quaterniond(rotation[0], rotation[1], rotation[2], rotation[3])
            .normalized(),
        Eigen::Vector3d(translation[0], translation[1], translation[2])};
  }
};

}  // namespace

void BundleAdjustmentOptions::Check() const {
  if (!(loss_scale_px > 0) || !(prior_loss_scale > 0)) {
    throw std::invalid_argument("loss scales must be > 0");
  }
  if (max_num_iterations < 1)
    throw std::invalid_argument("max_num_iterations must be >= 1");
}

std::string BundleAdjustmentSummary::BriefReport() const {
  return fmt::format(
      "{} images, {} points, {} residuals: RMSE {:.3f} -> {:.3f} px in {} "
      "iterations, {:.2f} s{}",
      images, points, residuals, initial_rmse_px, final_rmse_px, iterations,
      time_s, converged ? "" : " (not converged)");
}

BundleAdjustmentSummary BundleAdjust(const BundleAdjustmentOptions& options,
                                     const BundleAdjustmentConfig& config,
                                     Reconstruction* rec) {
  options.Check();
  Timer timer;
  BundleAdjustmentSummary summary;
  // Points seen by the variable images.
  std::unordered_set<int64_t> point_ids;
  for (const int64_t id : config.variable_images) {
    for (const int64_t p : rec->images.at(id).point3D_ids) {
      if (p >= 0) point_ids.insert(p);
    }
  }
  if (point_ids.empty()) return summary;

  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  std::map<int64_t, PoseBlock> poses;
  std::map<int64_t, std::array<double, kNumCameraParams>> cameras;
  auto pose_of = [&](int64_t image_id) -> PoseBlock& {
    auto [it, inserted] = poses.try_emplace(image_id);
    if (inserted) {
      it->second = PoseBlock::From(rec->images.at(image_id).cam_from_world);
    }
    return it->second;
  };
  // Rig mode: one rig_from_world per exposure, one cam_from_rig per camera.
  std::map<int64_t, PoseBlock> rig_poses, rig_cameras;
  std::map<int64_t, int64_t> rig_images;  // image id: exposure
  auto in_rig = [&](const SfmImage& image) {
    return options.rig_constraints && image.exposure >= 0 &&
           rec->cam_from_rig.count(image.camera_id);
  };
  auto rig_blocks_of =
      [&](const SfmImage& image) -> std::pair<PoseBlock*, PoseBlock*> {
    const Rigid3d& cam_from_rig = rec->cam_from_rig.at(image.camera_id);
    auto [c, c_new] = rig_cameras.try_emplace(image.camera_id);
    if (c_new) c->second = PoseBlock::From(cam_from_rig);
    auto [r, r_new] = rig_poses.try_emplace(image.exposure);
    if (r_new) {
      // rig_from_world = cam_from_rig^-1 * cam_from_world.
      const Rigid3d rig_from_cam = cam_from_rig.Inverse();
      const Rigid3d& c2w = image.cam_from_world;
      r->second = PoseBlock::From(
          {rig_from_cam.rotation * c2w.rotation,
           rig_from_cam.rotation * c2w.translation + rig_from_cam.translation});
    }
    rig_images[image.image_id] = image.exposure;
    return {&r->second, &c->second};
  };
  ceres::LossFunction* loss = new ceres::SoftLOneLoss(options.loss_scale_px);
  auto add_observation = [&](int64_t image_id, const Eigen::Vector2d& observed,
                             double* point) {
    const SfmImage& image = rec->images.at(image_id);
    auto [cam, inserted] = cameras.try_emplace(image.camera_id);
    if (inserted) {
      cam->second = rec->cameras.at(image.camera_id).intrinsics.Params();
    }
    if (in_rig(image)) {
      auto [rig, cam_from_rig] = rig_blocks_of(image);
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RigReprojectionCost, 2,
                                          kNumCameraParams, 4, 3, 4, 3, 3>(
              new RigReprojectionCost(observed)),
          loss, cam->second.data(), rig->rotation.data(),
          rig->translation.data(), cam_from_rig->rotation.data(),
          cam_from_rig->translation.data(), point);
      return;
    }
    const bool constant_pose = !config.variable_images.count(image_id) ||
                               config.constant_images.count(image_id);
    if (!config.refine_intrinsics && constant_pose) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<FixedPoseReprojectionCost, 2, 3>(
              new FixedPoseReprojectionCost(observed, cam->second,
                                            image.cam_from_world)),
          loss, point);
      return;
    }
    PoseBlock& pose = pose_of(image_id);
    if (!config.refine_intrinsics) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<FixedCameraReprojectionCost, 2, 4, 3,
                                          3>(
              new FixedCameraReprojectionCost(observed, cam->second)),
          loss, pose.rotation.data(), pose.translation.data(), point);
      return;
    }
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<ReprojectionCost, 2, kNumCameraParams,
                                        4, 3, 3>(
            new ReprojectionCost(observed)),
        loss, cam->second.data(), pose.rotation.data(), pose.translation.data(),
        point);
  };
  double initial2 = 0;
  for (const int64_t pid : point_ids) {
    SfmPoint& point = rec->mutable_point(pid);
    for (const TrackElement& e : point.track) {
      const SfmImage& image = rec->images.at(e.image_id);
      initial2 += std::pow(rec->ReprojectionError(point.xyz, e), 2);
      add_observation(e.image_id, image.points2D[e.point2D_idx],
                      point.xyz.data());
      ++summary.residuals;
    }
  }
  // Control points: observations in registered images, and the survey.
  size_t control = 0;
  if (config.control_points) {
    for (ControlPointBlock& cp : *config.control_points) {
      bool used = false;
      for (const auto& [image_id, pixel] : cp.observations) {
        if (!rec->images.at(image_id).registered) continue;
        add_observation(image_id, pixel, cp.xyz.data());
        used = true;
      }
      if (!used) continue;
      ++control;
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PointPriorCost, 3, 3>(
              new PointPriorCost(cp.known, cp.sigma)),
          new ceres::HuberLoss(options.prior_loss_scale), cp.xyz.data());
    }
  }
  summary.points = point_ids.size();
  summary.images = poses.size() + rig_images.size();
  summary.initial_rmse_px = std::sqrt(initial2 / summary.residuals);

  const bool priors = options.use_position_priors || control >= 3;
  for (auto& [image_id, pose] : poses) {
    problem.SetManifold(pose.rotation.data(), new ceres::QuaternionManifold);
    const bool variable = config.variable_images.count(image_id) &&
                          !config.constant_images.count(image_id) &&
                          (priors || image_id != config.gauge_image1);
    if (!variable) {
      problem.SetParameterBlockConstant(pose.rotation.data());
      problem.SetParameterBlockConstant(pose.translation.data());
      continue;
    }
    const SfmImage& image = rec->images.at(image_id);
    if (options.use_position_priors && image.prior_center) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PositionPriorCost, 3, 4, 3>(
              new PositionPriorCost(*image.prior_center, image.prior_sigma)),
          new ceres::HuberLoss(options.prior_loss_scale), pose.rotation.data(),
          pose.translation.data());
    }
    if (!priors && image_id == config.gauge_image2) {
      // Scale: the largest component of the translation stays.
      int largest = 0;
      for (int k = 1; k < 3; ++k) {
        if (std::abs(pose.translation[k]) > std::abs(pose.translation[largest]))
          largest = k;
      }
      problem.SetManifold(pose.translation.data(),
                          new ceres::SubsetManifold(3, {largest}));
    }
  }
  const int64_t reference_camera =
      rec->cameras.empty() ? -1 : rec->cameras.begin()->first;
  for (auto& [camera_id, block] : rig_cameras) {
    problem.SetManifold(block.rotation.data(), new ceres::QuaternionManifold);
    if (!options.refine_cam_from_rig || camera_id == reference_camera) {
      problem.SetParameterBlockConstant(block.rotation.data());
      problem.SetParameterBlockConstant(block.translation.data());
    }
  }
  std::set<int64_t> fixed_exposures;
  for (const auto& [image_id, exposure] : rig_images) {
    if (!config.variable_images.count(image_id) ||
        config.constant_images.count(image_id) ||
        (!priors && image_id == config.gauge_image1)) {
      fixed_exposures.insert(exposure);
    }
  }
  for (auto& [exposure, block] : rig_poses) {
    problem.SetManifold(block.rotation.data(), new ceres::QuaternionManifold);
    if (fixed_exposures.count(exposure)) {
      problem.SetParameterBlockConstant(block.rotation.data());
      problem.SetParameterBlockConstant(block.translation.data());
    }
  }
  if (options.use_position_priors) {
    for (const auto& [image_id, exposure] : rig_images) {
      const SfmImage& image = rec->images.at(image_id);
      if (!image.prior_center || fixed_exposures.count(exposure)) continue;
      PoseBlock& rig = rig_poses.at(exposure);
      PoseBlock& cam = rig_cameras.at(image.camera_id);
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RigPositionPriorCost, 3, 4, 3, 4, 3>(
              new RigPositionPriorCost(*image.prior_center, image.prior_sigma)),
          new ceres::HuberLoss(options.prior_loss_scale), rig.rotation.data(),
          rig.translation.data(), cam.rotation.data(), cam.translation.data());
    }
  }
  std::vector<int> fixed;
  if (config.refine_intrinsics) {
    if (!options.refine_focal) fixed.push_back(kFocal);
    if (!options.refine_principal_point) {
      fixed.push_back(kCx);
      fixed.push_back(kCy);
    }
    if (!options.refine_radial) {
      fixed.push_back(kK1);
      fixed.push_back(kK2);
    }
    if (!options.refine_k3) fixed.push_back(kK3);
    if (!options.refine_tangential) {
      fixed.push_back(kP1);
      fixed.push_back(kP2);
    }
  }
  for (auto& [camera_id, params] : cameras) {
    if (!problem.HasParameterBlock(params.data())) continue;  // held fixed
    const SfmCamera& camera = rec->cameras.at(camera_id);
    if (config.refine_intrinsics && options.refine_focal &&
        options.focal_prior_sigma > 0 && camera.focal_known &&
        camera.prior_focal_px > 0) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<FocalPriorCost, 1, kNumCameraParams>(
              new FocalPriorCost(camera.prior_focal_px,
                                 options.focal_prior_sigma)),
          nullptr, params.data());
    }
    if (!config.refine_intrinsics ||
        fixed.size() == static_cast<size_t>(kNumCameraParams)) {
      problem.SetParameterBlockConstant(params.data());
    } else if (!fixed.empty()) {
      problem.SetManifold(params.data(),
                          new ceres::SubsetManifold(kNumCameraParams, fixed));
    }
  }

  ceres::Solver::Options solver;
  const size_t n = summary.images;
  if (n <= static_cast<size_t>(options.max_images_dense)) {
    solver.linear_solver_type = ceres::DENSE_SCHUR;
  } else if (n <= static_cast<size_t>(options.max_images_sparse)) {
    solver.linear_solver_type = ceres::SPARSE_SCHUR;
  } else {
    solver.linear_solver_type = ceres::ITERATIVE_SCHUR;
    solver.preconditioner_type = ceres::SCHUR_JACOBI;
  }
  solver.max_num_iterations = options.max_num_iterations;
  // Ceres's threads cost more in locking than they give on small problems
  // (measured: a 90-image block maps in 22.6 s on one thread, 29.7 s on two).
  solver.num_threads =
      summary.residuals < static_cast<size_t>(options.min_residuals_per_thread)
          ? 1
          : std::min<int>(ResolveNumThreads(options.num_threads),
                          summary.residuals / options.min_residuals_per_thread);
  solver.function_tolerance = 1e-6;
  solver.gradient_tolerance = 1e-10;
  solver.parameter_tolerance = 1e-8;
  solver.minimizer_progress_to_stdout = false;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary result;
  ceres::Solve(solver, &problem, &result);
  summary.iterations = static_cast<int>(result.iterations.size());
  summary.converged = result.termination_type == ceres::CONVERGENCE;

  for (const auto& [image_id, pose] : poses) {
    rec->images.at(image_id).cam_from_world = pose.ToRigid();
  }
  for (const auto& [camera_id, block] : rig_cameras) {
    rec->cam_from_rig[camera_id] = block.ToRigid();
  }
  // Every registered image of an adjusted exposure follows its rig.
  for (auto& [image_id, image] : rec->images) {
    if (!image.registered || !in_rig(image)) continue;
    auto r = rig_poses.find(image.exposure);
    if (r == rig_poses.end()) continue;
    const Rigid3d rig_from_world = r->second.ToRigid();
    const Rigid3d& cam_from_rig = rec->cam_from_rig.at(image.camera_id);
    image.cam_from_world = {
        (cam_from_rig.rotation * rig_from_world.rotation).normalized(),
        cam_from_rig.rotation * rig_from_world.translation +
            cam_from_rig.translation};
  }
  for (const auto& [camera_id, params] : cameras) {
    rec->cameras.at(camera_id).intrinsics.SetParams(params.data());
  }
  double final2 = 0;
  for (const int64_t pid : point_ids) {
    const SfmPoint& point = rec->point(pid);
    for (const TrackElement& e : point.track) {
      final2 += std::pow(rec->ReprojectionError(point.xyz, e), 2);
    }
  }
  summary.final_rmse_px = std::sqrt(final2 / summary.residuals);
  summary.time_s = timer.ElapsedSeconds();
  return summary;
}

}  // namespace obsfm
