#include "obsfm/sfm/bundle_adjustment/bundle_adjustment.h"

#include <ceres/ceres.h>
#include <ceres/product_manifold.h>
#include <ceres/rotation.h>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <map>
#include <memory>
#include <stdexcept>
#include <unordered_set>

#include "obsfm/sfm/bundle_adjustment/reprojection_cost.h"
#include "obsfm/util/threading.h"
#include "obsfm/util/timer.h"

namespace obsfm {
namespace {

// Pixel residual of one observation through a rig (the single-image
// residuals are the analytic ones of reprojection_cost.h): camera[8],
// cam_from_world pose[7] (quaternion w x y z, translation), point.
template <typename T>
void ReprojectionResidual(const T* camera, const T* pose, const T* point,
                          const Eigen::Vector2d& observed, T* residual) {
  T x[3];
  ceres::UnitQuaternionRotatePoint(pose, point, x);
  for (int k = 0; k < 3; ++k) x[k] += pose[4 + k];
  if (x[2] <= T(1e-12)) {
    residual[0] = residual[1] = T(1e6);
    return;
  }
  T pixel[2];
  ProjectWithParams(camera, x, pixel);
  residual[0] = pixel[0] - T(observed.x());
  residual[1] = pixel[1] - T(observed.y());
}

// The residual of an observation in a rolling-shutter image through a rig
// (RollingShutterReprojectionCost's, on any scalar type): the point read at
// the time of the row it lands on (one fixed-point step from the observed
// row; rolling_shutter.h), motion[6] the image's velocities.
template <typename T>
void RollingShutterResidual(const T* camera, const T* pose, const T* motion,
                            const T* point, const Eigen::Vector2d& observed,
                            double readout_s, int height, T* residual) {
  T x[3];
  ceres::UnitQuaternionRotatePoint(pose, point, x);
  for (int k = 0; k < 3; ++k) x[k] += pose[4 + k];
  T pixel[2];
  if (!ProjectRollingShutter(camera, x, motion, readout_s, height,
                             T(observed.y()), 1, pixel)) {
    residual[0] = residual[1] = T(1e6);
    return;
  }
  residual[0] = pixel[0] - T(observed.x());
  residual[1] = pixel[1] - T(observed.y());
}

// An image's velocities against their expected values (no turn; no
// motion, or the GNSS track's velocity), in sigmas: without a track as the
// displacement each difference causes over the readout (pixels at the
// image's median depth), with one its linear velocity in m/s. Angle and
// translation trade off over flat ground, and a weak image could otherwise
// take any shear.
struct MotionPriorCost {
  MotionPriorCost(const Eigen::Vector3d& angular_scale, double linear_scale,
                  const Eigen::Vector3d& linear)
      : angular_scale(angular_scale),
        linear_scale(linear_scale),
        linear(linear) {}
  template <typename T>
  bool operator()(const T* motion, T* residual) const {
    for (int k = 0; k < 3; ++k) {
      residual[k] = T(angular_scale[k]) * motion[k];
      residual[k + 3] = T(linear_scale) * (motion[k + 3] - T(linear[k]));
    }
    return true;
  }
  Eigen::Vector3d angular_scale;  // per camera axis
  double linear_scale;
  Eigen::Vector3d linear;
};

// Camera centre -R^T t of a pose[7] against its GNSS prior, in sigmas.
struct PositionPriorCost {
  PositionPriorCost(const Eigen::Vector3d& prior, const Eigen::Vector3d& sigma)
      : prior(prior), sigma(sigma) {}
  template <typename T>
  bool operator()(const T* pose, T* residual) const {
    const T inverse[4] = {pose[0], -pose[1], -pose[2], -pose[3]};
    T center[3];
    ceres::UnitQuaternionRotatePoint(inverse, pose + 4, center);
    for (int k = 0; k < 3; ++k) {
      residual[k] = (-center[k] - T(prior[k])) / T(sigma[k]);
    }
    return true;
  }
  Eigen::Vector3d prior, sigma;
};

// cam_from_world = cam_from_rig * rig_from_world of poses[7], on any
// scalar type.
template <typename T>
void ComposeRig(const T* rig_from_world, const T* cam_from_rig,
                T* cam_from_world) {
  ceres::QuaternionProduct(cam_from_rig, rig_from_world, cam_from_world);
  ceres::UnitQuaternionRotatePoint(cam_from_rig, rig_from_world + 4,
                                   cam_from_world + 4);
  for (int k = 0; k < 3; ++k) cam_from_world[4 + k] += cam_from_rig[4 + k];
}

// The reprojection residual through a rig.
struct RigReprojectionCost {
  explicit RigReprojectionCost(const Eigen::Vector2d& observed)
      : observed(observed) {}
  template <typename T>
  bool operator()(const T* camera, const T* rig_from_world,
                  const T* cam_from_rig, const T* point, T* residual) const {
    T pose[kPoseParams];
    ComposeRig(rig_from_world, cam_from_rig, pose);
    ReprojectionResidual(camera, pose, point, observed, residual);
    return true;
  }
  Eigen::Vector2d observed;
};

// RollingShutterResidual through a rig.
struct RigRollingShutterCost {
  Eigen::Vector2d observed;
  double readout_s;
  int height;
  template <typename T>
  bool operator()(const T* camera, const T* rig_from_world,
                  const T* cam_from_rig, const T* motion, const T* point,
                  T* residual) const {
    T pose[kPoseParams];
    ComposeRig(rig_from_world, cam_from_rig, pose);
    RollingShutterResidual(camera, pose, motion, point, observed, readout_s,
                           height, residual);
    return true;
  }
};

// PositionPriorCost through a rig.
struct RigPositionPriorCost {
  RigPositionPriorCost(const Eigen::Vector3d& prior,
                       const Eigen::Vector3d& sigma)
      : cost(prior, sigma) {}
  template <typename T>
  bool operator()(const T* rig_from_world, const T* cam_from_rig,
                  T* residual) const {
    T pose[kPoseParams];
    ComposeRig(rig_from_world, cam_from_rig, pose);
    return cost(pose, residual);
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

// The radial distortion against the prior's, as the change of the radial
// displacement (pixels at the prior's focal length, in sigmas) at four
// radii out to the image corner: a prior on the curve, not on k1 k2 k3,
// which trade off against each other.
struct DistortionPriorCost {
  static constexpr int kRadii = 4;
  DistortionPriorCost(const CameraIntrinsics& prior, double sigma_px)
      : prior(prior.Params()), scale(prior.focal_px / sigma_px) {
    for (int i = 0; i < kRadii; ++i) {
      radius[i] = prior.CornerRadius() * (i + 1) / kRadii;
    }
  }
  template <typename T>
  static T Radial(const T* params, double r) {
    const T r2 = T(r * r);
    return T(r) * r2 * (params[kK1] + r2 * (params[kK2] + r2 * params[kK3]));
  }
  template <typename T>
  bool operator()(const T* camera, T* residual) const {
    for (int i = 0; i < kRadii; ++i) {
      residual[i] = T(scale) * (Radial(camera, radius[i]) -
                                Radial(prior.data(), radius[i]));
    }
    return true;
  }
  std::array<double, kNumCameraParams> prior;
  double scale;
  double radius[kRadii];
};

// A pose's parameters: quaternion w x y z, translation.
std::array<double, kPoseParams> PoseParams(const Rigid3d& t) {
  const Eigen::Quaterniond q = t.rotation.normalized();
  return {q.w(),
          q.x(),
          q.y(),
          q.z(),
          t.translation.x(),
          t.translation.y(),
          t.translation.z()};
}

// The parameter blocks of one adjustment in one buffer, in the order they
// are first used. Ceres orders the blocks of an elimination group by their
// addresses: blocks spread over the heap would make the solve's order of
// summation, and so its last digits, depend on the heap's history (what
// ran before in the process), where the same inputs must give the same
// model.
class ParameterArena {
 public:
  explicit ParameterArena(size_t capacity)
      : values_(new double[capacity]), capacity_(capacity) {}

  // A block holding a copy of values[0..n).
  double* Add(const double* values, size_t n) {
    if (used_ + n > capacity_) {
      throw std::logic_error("bundle adjustment: parameter arena too small");
    }
    double* block = values_.get() + used_;
    std::copy(values, values + n, block);
    used_ += n;
    return block;
  }

 private:
  std::unique_ptr<double[]> values_;
  size_t capacity_ = 0, used_ = 0;
};

// One parameter block a pose: the Schur eliminator then sees one camera
// block per image (a quarter of the cells of separate rotation and
// translation blocks) of one size, its specialised kernels.
struct PoseBlock {
  double* params = nullptr;  // kPoseParams, in the adjustment's arena

  double* data() const { return params; }
  Rigid3d ToRigid() const {
    return {Eigen::Quaterniond(params[0], params[1], params[2], params[3])
                .normalized(),
            Eigen::Vector3d(params[4], params[5], params[6])};
  }
};

std::array<double, kNumCameraParams> CameraParams(const double* block) {
  std::array<double, kNumCameraParams> params;
  std::copy(block, block + kNumCameraParams, params.begin());
  return params;
}

// Rotation on the unit sphere, translation free or (scale gauge) with one
// component held.
ceres::Manifold* PoseManifold(int held_translation = -1) {
  if (held_translation < 0) {
    return new ceres::ProductManifold<ceres::QuaternionManifold,
                                      ceres::EuclideanManifold<3>>();
  }
  return new ceres::ProductManifold<ceres::QuaternionManifold,
                                    ceres::SubsetManifold>(
      ceres::QuaternionManifold(),
      ceres::SubsetManifold(3, {held_translation}));
}

// One adjustment, in steps: the points of the variable images and their
// observations, control points, then the parameterisation of poses (gauge,
// GNSS priors), rigs and cameras (self-calibration), the solve, and the
// write-back into the reconstruction.
class BundleAdjuster {
 public:
  BundleAdjuster(const BundleAdjustmentOptions& options,
                 const BundleAdjustmentConfig& config, Reconstruction* rec)
      : options_(options), config_(config), rec_(rec), problem_([] {
          ceres::Problem::Options o;
          o.loss_function_ownership = ceres::TAKE_OWNERSHIP;
          return o;
        }()) {}

  BundleAdjustmentSummary Run() {
    options_.Check();
    Timer timer;
    if (!CollectPoints()) return summary_;
    arena_ = std::make_unique<ParameterArena>(ArenaCapacity());
    loss_ = new ceres::SoftLOneLoss(options_.loss_scale_px);
    AddPointObservations();
    AddControlPoints();
    summary_.points = point_ids_.size();
    summary_.images = poses_.size() + rig_images_.size();
    if (config_.compute_rmse) {
      summary_.initial_rmse_px = std::sqrt(initial2_ / summary_.residuals);
    }
    // Three control points or the GNSS priors fix the gauge.
    gauge_from_priors_ = options_.use_position_priors || control_ >= 3;
    ParameterizePoses();
    ParameterizeRig();
    AddPositionPriors();
    ParameterizeCameras();
    ParameterizeMotions();
    Solve();
    if (HoldImplausibleMotions()) Solve();
    WriteBack();
    summary_.time_s = timer.ElapsedSeconds();
    BundleAdjustmentTimes& times = summary_.times;
    times.setup_s = std::max(
        0.0, summary_.time_s - times.evaluation_s - times.linear_solver_s);
    return summary_;
  }

 private:
  // The points seen by the variable images; false when there are none.
  bool CollectPoints() {
    for (const int64_t id : config_.variable_images) {
      for (const int64_t p : rec_->images.at(id).point3D_ids) {
        if (p >= 0) point_ids_.insert(p);
      }
    }
    return !point_ids_.empty();
  }

  // Every block this adjustment can have: its points and control points,
  // a pose an image, exposure and rig camera, intrinsics a camera.
  size_t ArenaCapacity() const {
    const size_t control =
        config_.control_points ? config_.control_points->size() : 0;
    return 3 * (point_ids_.size() + control) +
           kPoseParams * (2 * rec_->images.size() + rec_->cameras.size()) +
           kMotionParams * rec_->images.size() +
           kNumCameraParams * rec_->cameras.size();
  }

  PoseBlock NewPose(const Rigid3d& pose) {
    return {arena_->Add(PoseParams(pose).data(), kPoseParams)};
  }

  PoseBlock& PoseOf(int64_t image_id) {
    auto [it, inserted] = poses_.try_emplace(image_id);
    if (inserted)
      it->second = NewPose(rec_->images.at(image_id).cam_from_world);
    return it->second;
  }

  // Rig mode: one rig_from_world per exposure, one cam_from_rig per camera.
  bool InRig(const SfmImage& image) const {
    return options_.rig_constraints && image.exposure >= 0 &&
           rec_->cam_from_rig.count(image.camera_id);
  }

  std::pair<PoseBlock*, PoseBlock*> RigBlocksOf(const SfmImage& image) {
    const Rigid3d& cam_from_rig = rec_->cam_from_rig.at(image.camera_id);
    auto [c, c_new] = rig_cameras_.try_emplace(image.camera_id);
    if (c_new) c->second = NewPose(cam_from_rig);
    auto [r, r_new] = rig_poses_.try_emplace(image.exposure);
    if (r_new) {
      // rig_from_world = cam_from_rig^-1 * cam_from_world.
      const Rigid3d rig_from_cam = cam_from_rig.Inverse();
      const Rigid3d& c2w = image.cam_from_world;
      r->second = NewPose(
          {rig_from_cam.rotation * c2w.rotation,
           rig_from_cam.rotation * c2w.translation + rig_from_cam.translation});
    }
    rig_images_[image.image_id] = image.exposure;
    return {&r->second, &c->second};
  }

  bool RefinesCamera(int64_t camera_id) const {
    return config_.refine_intrinsics &&
           !config_.constant_cameras.count(camera_id);
  }

  // The image's velocities (a rolling-shutter image's).
  double* MotionOf(int64_t image_id) {
    auto [it, inserted] = motions_.try_emplace(image_id);
    if (inserted) {
      it->second =
          arena_->Add(rec_->images.at(image_id).motion.data(), kMotionParams);
    }
    return it->second;
  }

  // A rolling-shutter observation: every block in the residual, the held
  // ones set constant with the others of their kind.
  void AddRollingShutterObservation(const SfmImage& image,
                                    const Eigen::Vector2d& observed,
                                    double* camera, double* point) {
    const SfmCamera& sfm_camera = rec_->cameras.at(image.camera_id);
    const double readout = sfm_camera.readout_s;
    const int height = sfm_camera.intrinsics.height;
    double* motion = MotionOf(image.image_id);
    if (InRig(image)) {
      auto [rig, cam_from_rig] = RigBlocksOf(image);
      problem_.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RigRollingShutterCost, 2,
                                          kNumCameraParams, kPoseParams,
                                          kPoseParams, kMotionParams, 3>(
              new RigRollingShutterCost{observed, readout, height}),
          loss_, camera, rig->data(), cam_from_rig->data(), motion, point);
      return;
    }
    problem_.AddResidualBlock(new RollingShutterReprojectionCost(
                                  observed.x(), observed.y(), readout, height),
                              loss_, camera, PoseOf(image.image_id).data(),
                              motion, point);
  }

  // One reprojection residual, with the cost whose blocks vary here.
  void AddObservation(int64_t image_id, const Eigen::Vector2d& observed,
                      double* point) {
    const SfmImage& image = rec_->images.at(image_id);
    auto [cam, inserted] = cameras_.try_emplace(image.camera_id);
    if (inserted) {
      cam->second = arena_->Add(
          rec_->cameras.at(image.camera_id).intrinsics.Params().data(),
          kNumCameraParams);
    }
    if (rec_->cameras.at(image.camera_id).RollingShutter()) {
      AddRollingShutterObservation(image, observed, cam->second, point);
      return;
    }
    if (InRig(image)) {
      auto [rig, cam_from_rig] = RigBlocksOf(image);
      problem_.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RigReprojectionCost, 2,
                                          kNumCameraParams, kPoseParams,
                                          kPoseParams, 3>(
              new RigReprojectionCost(observed)),
          loss_, cam->second, rig->data(), cam_from_rig->data(), point);
      return;
    }
    const bool constant_pose = HoldsPose(image);
    const bool constant_camera = !RefinesCamera(image.camera_id);
    if (constant_camera && constant_pose) {
      problem_.AddResidualBlock(
          new FixedPoseReprojectionCost(observed.x(), observed.y(),
                                        CameraParams(cam->second),
                                        PoseParams(image.cam_from_world)),
          loss_, point);
      return;
    }
    PoseBlock& pose = PoseOf(image_id);
    if (constant_camera) {
      problem_.AddResidualBlock(
          new FixedCameraReprojectionCost(observed.x(), observed.y(),
                                          CameraParams(cam->second)),
          loss_, pose.data(), point);
      return;
    }
    problem_.AddResidualBlock(new ReprojectionCost(observed.x(), observed.y()),
                              loss_, cam->second, pose.data(), point);
  }

  bool HoldsPose(const SfmImage& image) const {
    return !InRig(image) && (!config_.variable_images.count(image.image_id) ||
                             config_.constant_images.count(image.image_id));
  }

  // Pose and intrinsics held: the observation constrains its point alone.
  bool HoldsAllButPoint(const SfmImage& image) const {
    return HoldsPose(image) && !RefinesCamera(image.camera_id);
  }

  // Held by hold_points_min_constant_observations (see the config).
  bool HoldsPoint(const SfmPoint& point) const {
    const int min_constant = config_.hold_points_min_constant_observations;
    if (min_constant <= 0) return false;
    int variable = 0, constant = 0;
    bool focus = false;
    for (const TrackElement& e : point.track) {
      const SfmImage& image = rec_->images.at(e.image_id);
      if (e.image_id == config_.focus_image) focus = true;
      if (HoldsAllButPoint(image)) {
        ++constant;
      } else {
        ++variable;
      }
    }
    if (constant < min_constant) return false;
    return variable <= 1 || (config_.focus_image >= 0 && !focus);
  }

  void AddPointObservations() {
    const int max_constant = config_.max_constant_observations_per_point;
    for (const int64_t pid : point_ids_) {
      SfmPoint& point = rec_->mutable_point(pid);
      double* xyz = arena_->Add(point.xyz.data(), 3);
      point_blocks_.emplace_back(pid, xyz);
      const bool held = HoldsPoint(point);
      int constant = 0;
      for (const TrackElement& e : point.track) {
        const SfmImage& image = rec_->images.at(e.image_id);
        if (held && HoldsAllButPoint(image)) {
          continue;
        }
        if (max_constant > 0 && !config_.variable_images.count(e.image_id) &&
            !InRig(image) && ++constant > max_constant) {
          continue;
        }
        initial2_ += std::pow(rec_->ReprojectionError(point.xyz, e), 2);
        AddObservation(e.image_id, image.points2D[e.point2D_idx], xyz);
        observations_.emplace_back(pid, e);
        ++summary_.residuals;
      }
      if (held) held_points_.push_back(xyz);
    }
    for (double* xyz : held_points_) {
      // (A point seen only from held images has no residual here.)
      if (problem_.HasParameterBlock(xyz))
        problem_.SetParameterBlockConstant(xyz);
    }
  }

  // Control points: observations in registered images, and the survey.
  void AddControlPoints() {
    if (!config_.control_points) return;
    for (ControlPointBlock& cp : *config_.control_points) {
      double* xyz = arena_->Add(cp.xyz.data(), 3);
      control_blocks_.push_back(xyz);
      bool used = false;
      for (const auto& [image_id, pixel] : cp.observations) {
        if (!rec_->images.at(image_id).registered) continue;
        AddObservation(image_id, pixel, xyz);
        used = true;
      }
      if (!used) continue;
      ++control_;
      problem_.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PointPriorCost, 3, 3>(
              new PointPriorCost(cp.known, cp.sigma)),
          new ceres::HuberLoss(options_.prior_loss_scale), xyz);
    }
  }

  bool FixedByGauge(int64_t image_id) const {
    return !config_.variable_images.count(image_id) ||
           config_.constant_images.count(image_id) ||
           (!gauge_from_priors_ && image_id == config_.gauge_image1);
  }

  // Single-image poses: constant ones and the scale gauge.
  void ParameterizePoses() {
    for (auto& [image_id, pose] : poses_) {
      if (FixedByGauge(image_id)) {
        problem_.SetParameterBlockConstant(pose.data());
        continue;
      }
      int held = -1;
      if (!gauge_from_priors_ && image_id == config_.gauge_image2) {
        // Scale: the largest component of the translation stays.
        held = 0;
        for (int k = 1; k < 3; ++k) {
          if (std::abs(pose.params[4 + k]) > std::abs(pose.params[4 + held]))
            held = k;
        }
      }
      problem_.SetManifold(pose.data(), PoseManifold(held));
    }
  }

  // Rig cameras (the reference fixed) and exposures.
  void ParameterizeRig() {
    const int64_t reference_camera =
        rec_->cameras.empty() ? -1 : rec_->cameras.begin()->first;
    for (auto& [camera_id, block] : rig_cameras_) {
      problem_.SetManifold(block.data(), PoseManifold());
      if (!options_.refine_cam_from_rig || camera_id == reference_camera) {
        problem_.SetParameterBlockConstant(block.data());
      }
    }
    for (const auto& [image_id, exposure] : rig_images_) {
      if (FixedByGauge(image_id)) fixed_exposures_.insert(exposure);
    }
    for (auto& [exposure, block] : rig_poses_) {
      problem_.SetManifold(block.data(), PoseManifold());
      if (fixed_exposures_.count(exposure)) {
        problem_.SetParameterBlockConstant(block.data());
      }
    }
  }

  // GNSS camera-centre priors of the variable poses and exposures.
  void AddPositionPriors() {
    if (!options_.use_position_priors) return;
    for (auto& [image_id, pose] : poses_) {
      const SfmImage& image = rec_->images.at(image_id);
      if (FixedByGauge(image_id) || !image.prior_center) continue;
      problem_.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PositionPriorCost, 3, kPoseParams>(
              new PositionPriorCost(*image.prior_center, image.prior_sigma)),
          new ceres::HuberLoss(options_.prior_loss_scale), pose.data());
    }
    for (const auto& [image_id, exposure] : rig_images_) {
      const SfmImage& image = rec_->images.at(image_id);
      if (!image.prior_center || fixed_exposures_.count(exposure)) continue;
      PoseBlock& rig = rig_poses_.at(exposure);
      PoseBlock& cam = rig_cameras_.at(image.camera_id);
      problem_.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RigPositionPriorCost, 3, kPoseParams,
                                          kPoseParams>(
              new RigPositionPriorCost(*image.prior_center, image.prior_sigma)),
          new ceres::HuberLoss(options_.prior_loss_scale), rig.data(),
          cam.data());
    }
  }

  // The intrinsics a self-calibration holds (per the options).
  std::vector<int> FixedIntrinsics() const {
    std::vector<int> fixed;
    if (!config_.refine_intrinsics) return fixed;
    if (!options_.refine_focal) fixed.push_back(kFocal);
    if (!options_.refine_principal_point) {
      fixed.push_back(kCx);
      fixed.push_back(kCy);
    }
    if (!options_.refine_radial) {
      fixed.push_back(kK1);
      fixed.push_back(kK2);
    }
    if (!options_.refine_k3) fixed.push_back(kK3);
    if (!options_.refine_tangential) {
      fixed.push_back(kP1);
      fixed.push_back(kP2);
    }
    return fixed;
  }

  // Cameras: constant, or refined in part with soft priors on the focal
  // length and the distortion curve.
  void ParameterizeCameras() {
    const std::vector<int> fixed_by_options = FixedIntrinsics();
    for (auto& [camera_id, params] : cameras_) {
      if (!problem_.HasParameterBlock(params)) continue;  // held fixed
      std::vector<int> fixed = fixed_by_options;
      if (config_.focal_held_cameras.count(camera_id) &&
          std::find(fixed.begin(), fixed.end(), kFocal) == fixed.end()) {
        fixed.push_back(kFocal);
      }
      if (!config_.refine_intrinsics ||
          config_.constant_cameras.count(camera_id) ||
          fixed.size() == static_cast<size_t>(kNumCameraParams)) {
        problem_.SetParameterBlockConstant(params);
        continue;
      }
      AddIntrinsicsPriors(rec_->cameras.at(camera_id), fixed, params);
      if (!fixed.empty()) {
        problem_.SetManifold(
            params, new ceres::SubsetManifold(kNumCameraParams, fixed));
      }
    }
  }

  void AddIntrinsicsPriors(const SfmCamera& camera,
                           const std::vector<int>& fixed, double* params) {
    auto refined = [&](int k) {
      return std::find(fixed.begin(), fixed.end(), k) == fixed.end();
    };
    if (refined(kFocal) && options_.focal_prior_sigma > 0 &&
        camera.focal_known && camera.prior.focal_px > 0) {
      problem_.AddResidualBlock(
          new ceres::AutoDiffCostFunction<FocalPriorCost, 1, kNumCameraParams>(
              new FocalPriorCost(camera.prior.focal_px,
                                 options_.focal_prior_sigma)),
          nullptr, params);
    }
    if ((refined(kK1) || refined(kK2) || refined(kK3)) &&
        options_.distortion_prior_sigma_px > 0 && camera.distortion_known &&
        camera.prior.focal_px > 0) {
      problem_.AddResidualBlock(
          new ceres::AutoDiffCostFunction<DistortionPriorCost,
                                          DistortionPriorCost::kRadii,
                                          kNumCameraParams>(
              new DistortionPriorCost(camera.prior,
                                      options_.distortion_prior_sigma_px)),
          nullptr, params);
    }
  }

  // Velocities: held with their image's pose, when held before, and in a
  // model of fewer than min_images_for_motion images; else refined against
  // their prior.
  void ParameterizeMotions() {
    const bool refine = !motions_.empty() &&
                        rec_->NumRegistered() >=
                            static_cast<size_t>(options_.min_images_for_motion);
    for (auto& [image_id, motion] : motions_) {
      const SfmImage& image = rec_->images.at(image_id);
      const bool fixed = InRig(image)
                             ? fixed_exposures_.count(image.exposure) > 0
                             : FixedByGauge(image_id);
      if (!refine || fixed || image.motion_held) {
        problem_.SetParameterBlockConstant(motion);
        continue;
      }
      // A velocity never refined starts from the track's.
      const auto expected = ExpectedLinearVelocity(image);
      if (expected && std::all_of(motion + 3, motion + 6,
                                  [](double v) { return v == 0.0; })) {
        std::copy(expected->data(), expected->data() + 3, motion + 3);
      }
      AddMotionPrior(image, expected, motion);
    }
  }

  // In the GNSS frame (metres), the GNSS track's velocity in the image's
  // camera frame, when the image has one.
  std::optional<Eigen::Vector3d> ExpectedLinearVelocity(
      const SfmImage& image) const {
    if (!options_.use_position_priors || !image.track_velocity)
      return std::nullopt;
    return image.cam_from_world.rotation * *image.track_velocity;
  }

  // `expected`: the track's linear velocity (ExpectedLinearVelocity).
  void AddMotionPrior(const SfmImage& image,
                      const std::optional<Eigen::Vector3d>& expected,
                      double* motion) {
    const SfmCamera& camera = rec_->cameras.at(image.camera_id);
    std::vector<double> depths;
    for (const int64_t pid : image.point3D_ids) {
      if (pid < 0) continue;
      const double z = (image.cam_from_world * rec_->point(pid).xyz).z();
      if (z > 0) depths.push_back(z);
    }
    if (depths.empty()) {
      problem_.SetParameterBlockConstant(motion);
      return;
    }
    std::nth_element(depths.begin(), depths.begin() + depths.size() / 2,
                     depths.end());
    const double depth = depths[depths.size() / 2];
    const Eigen::Vector3d angular =
        180.0 / M_PI /
        Eigen::Vector3d(options_.turn_rate_sigma_deg_s,
                        options_.turn_rate_sigma_deg_s,
                        options_.axial_turn_rate_sigma_deg_s)
            .array();
    const double linear = expected
                              ? 1.0 / options_.track_velocity_sigma_m_s
                              : camera.intrinsics.focal_px * camera.readout_s /
                                    (options_.motion_prior_sigma_px * depth);
    problem_.AddResidualBlock(
        new ceres::AutoDiffCostFunction<MotionPriorCost, kMotionParams,
                                        kMotionParams>(new MotionPriorCost(
            angular, linear, expected.value_or(Eigen::Vector3d::Zero()))),
        nullptr, motion);
  }

  // In the GNSS frame (metres), velocities past what a flight allows, or
  // further from the GNSS track's than max_speed_off_track_m_s, are not
  // motion but a weak image taking up error: they are held at the track's
  // velocity (zero without one) and no turn. True when any was, for one
  // more solve.
  bool HoldImplausibleMotions() {
    if (!options_.use_position_priors) return false;
    bool held = false;
    for (auto& [image_id, motion] : motions_) {
      if (problem_.IsParameterBlockConstant(motion)) continue;
      const SfmImage& image = rec_->images.at(image_id);
      const Eigen::Map<const Eigen::Vector3d> linear(motion + 3);
      const double turn = Eigen::Map<const Eigen::Vector3d>(motion).norm();
      const auto expected = ExpectedLinearVelocity(image);
      const bool off_track = expected && (linear - *expected).norm() >
                                             options_.max_speed_off_track_m_s;
      if (turn <= options_.max_turn_rate_deg_s * M_PI / 180 &&
          linear.norm() <= options_.max_speed_m_s && !off_track) {
        continue;
      }
      std::fill(motion, motion + kMotionParams, 0.0);
      if (expected)
        std::copy(expected->data(), expected->data() + 3, motion + 3);
      problem_.SetParameterBlockConstant(motion);
      summary_.motion_held.push_back(image_id);
      held = true;
    }
    return held;
  }

  // Points first (eliminated), then the rest: given, Ceres need not find
  // an independent set in the problem's graph, which local BAs would pay
  // for again and again.
  std::shared_ptr<ceres::ParameterBlockOrdering> SchurOrdering() {
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (const auto& [pid, xyz] : point_blocks_) {
      if (problem_.HasParameterBlock(xyz)) ordering->AddElementToGroup(xyz, 0);
    }
    for (double* xyz : control_blocks_) {
      if (problem_.HasParameterBlock(xyz)) ordering->AddElementToGroup(xyz, 0);
    }
    auto add_rest = [&](double* block) {
      if (problem_.HasParameterBlock(block))
        ordering->AddElementToGroup(block, 1);
    };
    for (auto& [id, pose] : poses_) add_rest(pose.data());
    for (auto& [id, pose] : rig_poses_) add_rest(pose.data());
    for (auto& [id, pose] : rig_cameras_) add_rest(pose.data());
    for (auto& [id, params] : cameras_) add_rest(params);
    for (auto& [id, motion] : motions_) add_rest(motion);
    return ordering;
  }

  void Solve() {
    ceres::Solver::Options solver;
    const size_t n = VariablePoseBlocks();
    const double mean_track_length = static_cast<double>(summary_.residuals) /
                                     std::max<size_t>(1, point_ids_.size());
    if (n <= static_cast<size_t>(options_.max_images_dense)) {
      solver.linear_solver_type = ceres::DENSE_SCHUR;
    } else if (SparseSolveAvailable() &&
               (n <= static_cast<size_t>(options_.max_images_sparse) ||
                mean_track_length <= options_.max_mean_track_length_sparse)) {
      solver.linear_solver_type = ceres::SPARSE_SCHUR;
    } else {
      // Implicit: conjugate gradients on the reduced camera system without
      // forming it, whose explicit form costs a point's track length
      // squared in block products.
      solver.linear_solver_type = ceres::ITERATIVE_SCHUR;
      solver.use_explicit_schur_complement = false;
      solver.preconditioner_type = ceres::SCHUR_JACOBI;
    }
    solver.linear_solver_ordering = SchurOrdering();
    solver.max_num_iterations = options_.max_num_iterations;
    // Ceres's threads cost more in locking than they give on small
    // problems.
    const size_t per_thread = options_.min_residuals_per_thread;
    solver.num_threads =
        summary_.residuals < per_thread
            ? 1
            : std::min<int>(ResolveNumThreads(options_.num_threads),
                            summary_.residuals / per_thread);
    solver.function_tolerance = 1e-6;
    solver.gradient_tolerance = 1e-10;
    solver.parameter_tolerance = 1e-8;
    solver.minimizer_progress_to_stdout = false;
    solver.logging_type = ceres::SILENT;
    ceres::Solver::Summary result;
    ceres::Solve(solver, &problem_, &result);
    summary_.iterations = static_cast<int>(result.iterations.size());
    BundleAdjustmentTimes& times = summary_.times;
    times.evaluation_s = result.residual_evaluation_time_in_seconds +
                         result.jacobian_evaluation_time_in_seconds;
    times.linear_solver_s = result.linear_solver_time_in_seconds;
    for (const ceres::IterationSummary& step : result.iterations) {
      times.linear_solver_iterations += step.linear_solver_iterations;
    }
    summary_.converged = result.termination_type == ceres::CONVERGENCE;
  }

  static bool SparseSolveAvailable() {
    return ceres::IsSparseLinearAlgebraLibraryTypeAvailable(
               ceres::SUITE_SPARSE) ||
           ceres::IsSparseLinearAlgebraLibraryTypeAvailable(
               ceres::EIGEN_SPARSE);
  }

  // The size of the reduced camera system, in poses: constant ones (a local
  // adjustment's fixed neighbours) drop out of it.
  size_t VariablePoseBlocks() const {
    size_t n = 0;
    auto count = [&](const std::map<int64_t, PoseBlock>& blocks) {
      for (const auto& [id, pose] : blocks) {
        const double* data = pose.data();
        if (problem_.HasParameterBlock(data) &&
            !problem_.IsParameterBlockConstant(data))
          ++n;
      }
    };
    count(poses_);
    count(rig_poses_);
    return n;
  }

  void WriteBack() {
    for (const auto& [image_id, pose] : poses_) {
      rec_->images.at(image_id).cam_from_world = pose.ToRigid();
    }
    for (const auto& [camera_id, block] : rig_cameras_) {
      rec_->cam_from_rig[camera_id] = block.ToRigid();
    }
    // Every registered image of an adjusted exposure follows its rig.
    for (auto& [image_id, image] : rec_->images) {
      if (!image.registered || !InRig(image)) continue;
      auto r = rig_poses_.find(image.exposure);
      if (r == rig_poses_.end()) continue;
      const Rigid3d rig_from_world = r->second.ToRigid();
      const Rigid3d& cam_from_rig = rec_->cam_from_rig.at(image.camera_id);
      image.cam_from_world = {
          (cam_from_rig.rotation * rig_from_world.rotation).normalized(),
          cam_from_rig.rotation * rig_from_world.translation +
              cam_from_rig.translation};
    }
    for (const auto& [camera_id, params] : cameras_) {
      rec_->cameras.at(camera_id).intrinsics.SetParams(params);
    }
    for (const auto& [image_id, motion] : motions_) {
      SfmImage& image = rec_->images.at(image_id);
      std::copy(motion, motion + kMotionParams, image.motion.begin());
    }
    for (const int64_t image_id : summary_.motion_held) {
      rec_->images.at(image_id).motion_held = true;
    }
    for (const auto& [pid, xyz] : point_blocks_) {
      rec_->mutable_point(pid).xyz = Eigen::Map<const Eigen::Vector3d>(xyz);
    }
    for (size_t i = 0; i < control_blocks_.size(); ++i) {
      (*config_.control_points)[i].xyz =
          Eigen::Map<const Eigen::Vector3d>(control_blocks_[i]);
    }
    // Over the observations adjusted, as the initial RMSE.
    if (!config_.compute_rmse) return;
    double final2 = 0;
    for (const auto& [pid, e] : observations_) {
      final2 += std::pow(rec_->ReprojectionError(rec_->point(pid).xyz, e), 2);
    }
    summary_.final_rmse_px = std::sqrt(final2 / summary_.residuals);
  }

  const BundleAdjustmentOptions& options_;
  const BundleAdjustmentConfig& config_;
  Reconstruction* rec_;
  ceres::Problem problem_;
  ceres::LossFunction* loss_ = nullptr;  // owned by problem_
  BundleAdjustmentSummary summary_;
  std::unordered_set<int64_t> point_ids_;
  std::unique_ptr<ParameterArena> arena_;
  // The points' and control points' blocks in the arena (written back).
  std::vector<std::pair<int64_t, double*>> point_blocks_;
  std::vector<double*> control_blocks_;
  std::vector<double*> held_points_;
  std::map<int64_t, PoseBlock> poses_;
  std::map<int64_t, double*> cameras_;
  std::map<int64_t, double*> motions_;  // rolling-shutter images
  std::map<int64_t, PoseBlock> rig_poses_, rig_cameras_;
  std::map<int64_t, int64_t> rig_images_;  // image id: exposure
  std::set<int64_t> fixed_exposures_;
  size_t control_ = 0;
  std::vector<std::pair<int64_t, TrackElement>> observations_;
  double initial2_ = 0;
  bool gauge_from_priors_ = false;
};

}  // namespace

void BundleAdjustmentOptions::Check() const {
  if (!(loss_scale_px > 0) || !(prior_loss_scale > 0)) {
    throw std::invalid_argument("loss scales must be > 0");
  }
  if (!(focal_prior_sigma >= 0) || !(distortion_prior_sigma_px >= 0)) {
    throw std::invalid_argument(
        "focal_prior_sigma and distortion_prior_sigma_px must be >= 0");
  }
  if (!(motion_prior_sigma_px > 0) || !(turn_rate_sigma_deg_s > 0) ||
      !(axial_turn_rate_sigma_deg_s > 0) || !(max_speed_m_s > 0) ||
      !(max_speed_off_track_m_s > 0) || !(track_velocity_sigma_m_s > 0) ||
      !(max_turn_rate_deg_s > 0) || min_images_for_motion < 2) {
    throw std::invalid_argument(
        "motion_prior_sigma_px, turn_rate_sigma_deg_s, "
        "axial_turn_rate_sigma_deg_s, max_speed_m_s, "
        "max_speed_off_track_m_s, "
        "track_velocity_sigma_m_s and max_turn_rate_deg_s must be > 0, "
        "min_images_for_motion >= 2");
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

BundleAdjustmentTimes& BundleAdjustmentTimes::operator+=(
    const BundleAdjustmentTimes& other) {
  setup_s += other.setup_s;
  evaluation_s += other.evaluation_s;
  linear_solver_s += other.linear_solver_s;
  linear_solver_iterations += other.linear_solver_iterations;
  return *this;
}

std::string BundleAdjustmentTimes::Report() const {
  return fmt::format(
      "setup {:.2f} s, evaluation {:.2f} s, linear solver {:.2f} s ({} "
      "iterations)",
      setup_s, evaluation_s, linear_solver_s, linear_solver_iterations);
}

BundleAdjustmentSummary BundleAdjust(const BundleAdjustmentOptions& options,
                                     const BundleAdjustmentConfig& config,
                                     Reconstruction* rec) {
  return BundleAdjuster(options, config, rec).Run();
}

}  // namespace obsfm
