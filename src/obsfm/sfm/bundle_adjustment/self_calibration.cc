#include "obsfm/sfm/bundle_adjustment/self_calibration.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace obsfm {

void SelfCalibrationOptions::Check() const {
  if (!(max_focal_change > 0) || !(held_rmse_tolerance >= 0)) {
    throw std::invalid_argument(
        "max_focal_change must be > 0 and held_rmse_tolerance >= 0");
  }
  if (!(max_focal_change_rejected >= max_focal_change)) {
    throw std::invalid_argument(
        "max_focal_change_rejected must be >= max_focal_change");
  }
  if (min_images < 1 || min_observations < 0 ||
      !(min_focal_view_spread_deg >= 0)) {
    throw std::invalid_argument(
        "self-calibration min_images must be >= 1, min_observations >= 0, "
        "min_focal_view_spread_deg >= 0");
  }
}

const char* CalibrationStatusName(CameraCalibrationState::Status status) {
  using S = CameraCalibrationState::Status;
  switch (status) {
    case S::kNotRefined:
      return "not refined";
    case S::kRefined:
      return "refined";
    case S::kHeld:
      return "held at the prior";
    case S::kFocalHeld:
      return "focal held at the prior";
    case S::kPriorRejected:
      return "refined against the prior";
  }
  return "?";
}

bool RadialDistortionIsMonotonic(const CameraIntrinsics& k) {
  const double corner = k.CornerRadius();
  constexpr int kSteps = 64;
  for (int i = 1; i <= kSteps; ++i) {
    const double r2 = std::pow(corner * i / kSteps, 2);
    // d/dr of r (1 + k1 r^2 + k2 r^4 + k3 r^6).
    if (1 + r2 * (3 * k.k1 + r2 * (5 * k.k2 + r2 * 7 * k.k3)) <= 0) {
      return false;
    }
  }
  return true;
}

std::string UnphysicalIntrinsics(const CameraIntrinsics& k) {
  if (!std::isfinite(k.focal_px) || k.focal_px <= 0) {
    return fmt::format("focal length {} px", k.focal_px);
  }
  if (!(k.cx >= 0 && k.cx <= k.width && k.cy >= 0 && k.cy <= k.height)) {
    return fmt::format("principal point ({:.1f}, {:.1f}) outside the image",
                       k.cx, k.cy);
  }
  if (!RadialDistortionIsMonotonic(k)) {
    return fmt::format(
        "radial distortion k1 {:.4g} k2 {:.4g} k3 {:.4g} folds the image "
        "before its corner",
        k.k1, k.k2, k.k3);
  }
  return "";
}

std::string FocalOutOfBound(const SfmCamera& camera, double max_focal_change) {
  if (!camera.focal_known || !(camera.prior.focal_px > 0)) return "";
  // The share from the prior, as the message prints it (max(r, 1/r) - 1
  // held a focal 33 % below its prior "past a 50 % bound").
  const double ratio = camera.intrinsics.focal_px / camera.prior.focal_px;
  if (std::abs(ratio - 1) <= max_focal_change) return "";
  return fmt::format(
      "focal {:.1f} px is {:+.1f} % from the prior {:.1f} px "
      "(bound {:.0f} %)",
      camera.intrinsics.focal_px, 100 * (ratio - 1), camera.prior.focal_px,
      100 * max_focal_change);
}

std::string ImplausibleIntrinsics(const SfmCamera& camera,
                                  double max_focal_change, bool check_focal) {
  const std::string unphysical = UnphysicalIntrinsics(camera.intrinsics);
  if (!unphysical.empty() || !check_focal) return unphysical;
  return FocalOutOfBound(camera, max_focal_change);
}

namespace {

using Status = CameraCalibrationState::Status;

// Registered images and observations per camera.
std::map<int64_t, std::pair<int, int>> CameraSupport(
    const Reconstruction& rec) {
  std::map<int64_t, std::pair<int, int>> support;
  for (const auto& [id, image] : rec.images) {
    if (!image.registered) continue;
    auto& [images, observations] = support[image.camera_id];
    ++images;
    for (const int64_t pid : image.point3D_ids) observations += pid >= 0;
  }
  return support;
}

// The largest angle between the optical axis of a registered image and
// their mean direction, degrees.
double ViewSpreadDeg(const Reconstruction& rec) {
  std::vector<Eigen::Vector3d> axes;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& [id, image] : rec.images) {
    if (!image.registered) continue;
    axes.push_back(image.cam_from_world.rotation.conjugate() *
                   Eigen::Vector3d::UnitZ());
    mean += axes.back();
  }
  if (axes.empty()) return 0;
  if (!(mean.norm() > 1e-9)) return 180;
  mean.normalize();
  double min_cos = 1;
  for (const Eigen::Vector3d& a : axes)
    min_cos = std::min(min_cos, a.dot(mean));
  return std::acos(std::clamp(min_cos, -1.0, 1.0)) * 180 / M_PI;
}

// Which cameras this adjustment refines (the rest go to constant_cameras;
// those whose focal length the images cannot observe yet to
// focal_held_cameras).
std::vector<int64_t> ChooseRefinedCameras(
    const SelfCalibrationOptions& calibration, bool scale_from_priors,
    const Reconstruction& rec, SelfCalibrationState* state,
    BundleAdjustmentConfig* config) {
  const auto support = CameraSupport(rec);
  const bool focal_observed =
      scale_from_priors ||
      ViewSpreadDeg(rec) >= calibration.min_focal_view_spread_deg;
  std::vector<int64_t> refined;
  for (const auto& [id, camera] : rec.cameras) {
    const Status status = state->cameras[id].status;
    auto it = support.find(id);
    const bool constrained = it != support.end() &&
                             it->second.first >= calibration.min_images &&
                             it->second.second >= calibration.min_observations;
    if (status == Status::kHeld || !constrained) {
      config->constant_cameras.insert(id);
      continue;
    }
    if (status == Status::kFocalHeld || !focal_observed) {
      config->focal_held_cameras.insert(id);
    }
    refined.push_back(id);
  }
  return refined;
}

struct Failure {
  int64_t camera_id;
  std::string why;
  bool focal_only;    // physical, only beyond the focal bound
  bool hard = false;  // physical, beyond max_focal_change_rejected
};

// What an adjustment changes (poses and rolling-shutter velocities, rigs,
// intrinsics, points, control points), so that it can be undone without copying
// the reconstruction's keypoints and tracks.
class AdjustedState {
 public:
  AdjustedState(const Reconstruction& rec, const BundleAdjustmentConfig& config)
      : cam_from_rig_(rec.cam_from_rig) {
    for (const auto& [id, image] : rec.images) {
      if (!image.registered) continue;
      poses_[id] = image.cam_from_world;
      motions_[id] = {image.motion, image.motion_held};
    }
    for (const auto& [id, camera] : rec.cameras) {
      intrinsics_[id] = camera.intrinsics;
    }
    for (const auto& [id, point] : rec.points()) points_[id] = point.xyz;
    if (config.control_points) {
      for (const ControlPointBlock& c : *config.control_points) {
        control_.push_back(c.xyz);
      }
    }
  }

  void Restore(Reconstruction* rec,
               const BundleAdjustmentConfig& config) const {
    rec->cam_from_rig = cam_from_rig_;
    for (const auto& [id, pose] : poses_) {
      rec->images.at(id).cam_from_world = pose;
    }
    for (const auto& [id, motion] : motions_) {
      rec->images.at(id).motion = motion.first;
      rec->images.at(id).motion_held = motion.second;
    }
    for (const auto& [id, k] : intrinsics_) rec->cameras.at(id).intrinsics = k;
    for (const auto& [id, xyz] : points_) rec->mutable_point(id).xyz = xyz;
    for (size_t i = 0; i < control_.size(); ++i) {
      (*config.control_points)[i].xyz = control_[i];
    }
  }

  const CameraIntrinsics& intrinsics(int64_t camera_id) const {
    return intrinsics_.at(camera_id);
  }

 private:
  std::map<int64_t, Rigid3d> cam_from_rig_, poses_;
  std::map<int64_t, std::pair<ImageMotion, bool>> motions_;  // rolling shutter
  std::map<int64_t, CameraIntrinsics> intrinsics_;
  std::unordered_map<int64_t, Eigen::Vector3d> points_;
  std::vector<Eigen::Vector3d> control_;
};

// The refined cameras that fail the checks (the focal bound only while the
// prior is trusted).
std::vector<Failure> FindFailures(const SelfCalibrationOptions& calibration,
                                  const std::vector<int64_t>& refined,
                                  const Reconstruction& rec,
                                  SelfCalibrationState* state) {
  std::vector<Failure> failures;
  for (const int64_t id : refined) {
    CameraCalibrationState& s = state->cameras[id];
    const SfmCamera& camera = rec.cameras.at(id);
    Failure f{id, UnphysicalIntrinsics(camera.intrinsics), false};
    if (f.why.empty()) {
      // Past the hard bound nothing the data say counts.
      f.why = FocalOutOfBound(camera, calibration.max_focal_change_rejected);
      f.hard = !f.why.empty();
    }
    if (f.why.empty() && s.status != Status::kPriorRejected &&
        s.status != Status::kFocalHeld) {
      f.why = FocalOutOfBound(camera, calibration.max_focal_change);
      f.focal_only = true;
    }
    if (!f.why.empty()) {
      failures.push_back(f);
    } else if (s.status == Status::kNotRefined) {
      s.status = Status::kRefined;
    }
  }
  return failures;
}

// Resets a failed camera to its prior and holds it (see the header); the
// status it gets.
Status Hold(const Failure& f, const AdjustedState& before, Reconstruction* rec,
            BundleAdjustmentConfig* config) {
  SfmCamera& camera = rec->cameras.at(f.camera_id);
  if ((f.focal_only || f.hard) && !camera.distortion_known) {
    camera.intrinsics.focal_px = camera.prior.focal_px;
    config->focal_held_cameras.insert(f.camera_id);
    return Status::kFocalHeld;
  }
  // Without a known distortion the last checked intrinsics are held.
  camera.intrinsics =
      camera.distortion_known ? camera.prior : before.intrinsics(f.camera_id);
  config->constant_cameras.insert(f.camera_id);
  return Status::kHeld;
}

}  // namespace

BundleAdjustmentSummary BundleAdjustWithSelfCalibration(
    const SelfCalibrationOptions& calibration,
    const BundleAdjustmentOptions& options, BundleAdjustmentConfig config,
    Reconstruction* rec, SelfCalibrationState* state) {
  calibration.Check();
  if (!config.refine_intrinsics) return BundleAdjust(options, config, rec);
  const std::vector<int64_t> refined = ChooseRefinedCameras(
      calibration, options.use_position_priors, *rec, state, &config);
  if (refined.empty()) return BundleAdjust(options, config, rec);
  const AdjustedState before(*rec, config);
  const BundleAdjustmentSummary first = BundleAdjust(options, config, rec);
  const std::vector<Failure> failures =
      FindFailures(calibration, refined, *rec, state);
  if (failures.empty()) return first;

  // Redo from the state before, the failed cameras held.
  std::vector<double> wanted_focal;
  for (const Failure& f : failures) {
    wanted_focal.push_back(rec->cameras.at(f.camera_id).intrinsics.focal_px);
  }
  const AdjustedState refined_result(*rec, config);
  before.Restore(rec, config);
  std::vector<Status> held_status;
  for (const Failure& f : failures) {
    held_status.push_back(Hold(f, before, rec, &config));
  }
  const BundleAdjustmentSummary held = BundleAdjust(options, config, rec);
  const bool data_disagree =
      std::all_of(failures.begin(), failures.end(),
                  [](const Failure& f) { return f.focal_only; }) &&
      held.final_rmse_px >
          first.final_rmse_px * (1 + calibration.held_rmse_tolerance);
  for (size_t i = 0; i < failures.size(); ++i) {
    const Failure& f = failures[i];
    const Status status =
        data_disagree ? Status::kPriorRejected : held_status[i];
    state->cameras[f.camera_id] = {status, f.why, wanted_focal[i],
                                   first.final_rmse_px, held.final_rmse_px};
    const std::string line =
        data_disagree
            ? fmt::format(
                  "camera {}: {}, but holding the prior raises the RMSE from "
                  "{:.3f} to {:.3f} px: the prior is wrong, the refined value "
                  "is kept",
                  f.camera_id, f.why, first.final_rmse_px, held.final_rmse_px)
            : fmt::format(
                  "camera {}: {}; {} (RMSE {:.3f} px held, {:.3f} px "
                  "refined)",
                  f.camera_id, f.why, CalibrationStatusName(status),
                  held.final_rmse_px, first.final_rmse_px);
    spdlog::warn("self-calibration: {}", line);
    state->events.push_back(line);
  }
  // The kept adjustment's result; time spent on both (the mapper's profile).
  BundleAdjustmentSummary result = data_disagree ? first : held;
  result.time_s = first.time_s + held.time_s;
  result.times = first.times;
  result.times += held.times;
  if (data_disagree) refined_result.Restore(rec, config);
  return result;
}

}  // namespace obsfm
