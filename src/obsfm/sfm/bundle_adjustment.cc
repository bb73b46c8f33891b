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
    auto it = poses.find(image_id);
    if (it != poses.end()) return it->second;
    const Rigid3d& t = rec->images.at(image_id).cam_from_world;
    PoseBlock& block = poses[image_id];
    block.rotation = {t.rotation.w(), t.rotation.x(), t.rotation.y(),
                      t.rotation.z()};
    block.translation = {t.translation.x(), t.translation.y(),
                         t.translation.z()};
    return block;
  };
  ceres::LossFunction* loss = new ceres::SoftLOneLoss(options.loss_scale_px);
  double initial2 = 0;
  for (const int64_t pid : point_ids) {
    SfmPoint& point = rec->mutable_point(pid);
    for (const TrackElement& e : point.track) {
      const SfmImage& image = rec->images.at(e.image_id);
      PoseBlock& pose = pose_of(e.image_id);
      auto [cam, inserted] = cameras.try_emplace(image.camera_id);
      if (inserted) {
        cam->second = rec->cameras.at(image.camera_id).intrinsics.Params();
      }
      const Eigen::Vector2d& observed = image.points2D[e.point2D_idx];
      initial2 += std::pow(rec->ReprojectionError(point.xyz, e), 2);
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<ReprojectionCost, 2, kNumCameraParams,
                                          4, 3, 3>(
              new ReprojectionCost(observed)),
          loss, cam->second.data(), pose.rotation.data(),
          pose.translation.data(), point.xyz.data());
      ++summary.residuals;
    }
  }
  // Control points: observations in registered images, and the survey.
  size_t control = 0;
  if (config.control_points) {
    for (ControlPointBlock& cp : *config.control_points) {
      bool used = false;
      for (const auto& [image_id, pixel] : cp.observations) {
        const SfmImage& image = rec->images.at(image_id);
        if (!image.registered) continue;
        PoseBlock& pose = pose_of(image_id);
        auto [cam, inserted] = cameras.try_emplace(image.camera_id);
        if (inserted) {
          cam->second = rec->cameras.at(image.camera_id).intrinsics.Params();
        }
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<ReprojectionCost, 2,
                                            kNumCameraParams, 4, 3, 3>(
                new ReprojectionCost(pixel)),
            loss, cam->second.data(), pose.rotation.data(),
            pose.translation.data(), cp.xyz.data());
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
  summary.images = poses.size();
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
  solver.num_threads = ResolveNumThreads(options.num_threads);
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
    Rigid3d& t = rec->images.at(image_id).cam_from_world;
    t.rotation = Eigen::Quaterniond(pose.rotation[0], pose.rotation[1],
                                    pose.rotation[2], pose.rotation[3])
                     .normalized();
    t.translation = Eigen::Vector3d(pose.translation[0], pose.translation[1],
                                    pose.translation[2]);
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
