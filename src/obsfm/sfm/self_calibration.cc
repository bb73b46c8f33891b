#include "obsfm/sfm/self_calibration.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace obsfm {

void SelfCalibrationOptions::Check() const {
  if (!(max_focal_change > 0) || !(held_rmse_tolerance >= 0)) {
    throw std::invalid_argument(
        "max_focal_change must be > 0 and held_rmse_tolerance >= 0");
  }
  if (min_images < 1 || min_observations < 0) {
    throw std::invalid_argument(
        "self-calibration min_images must be >= 1, min_observations >= 0");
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
  const double corner = std::hypot(std::max(k.cx, k.width - k.cx),
                                   std::max(k.cy, k.height - k.cy)) /
                        k.focal_px;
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

std::string ImplausibleIntrinsics(const SfmCamera& camera,
                                  double max_focal_change, bool check_focal) {
  const CameraIntrinsics& k = camera.intrinsics;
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
  if (check_focal && camera.focal_known && camera.prior.focal_px > 0) {
    const double ratio = k.focal_px / camera.prior.focal_px;
    if (std::max(ratio, 1 / ratio) - 1 > max_focal_change) {
      return fmt::format(
          "focal {:.1f} px is {:+.1f} % from the prior {:.1f} "
          "px (bound {:.0f} %)",
          k.focal_px, 100 * (ratio - 1), camera.prior.focal_px,
          100 * max_focal_change);
    }
  }
  return "";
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

// Which cameras this adjustment refines (the rest go to constant_cameras).
std::vector<int64_t> ChooseRefinedCameras(
    const SelfCalibrationOptions& calibration, const Reconstruction& rec,
    SelfCalibrationState* state, BundleAdjustmentConfig* config) {
  const auto support = CameraSupport(rec);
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
    if (status == Status::kFocalHeld) config->focal_held_cameras.insert(id);
    refined.push_back(id);
  }
  return refined;
}

struct Failure {
  int64_t camera_id;
  std::string why;
  bool focal_only;  // only the focal bound failed
};

// Resets a failed camera to its prior and holds it (see the header).
void Hold(const Failure& f, const Reconstruction& before, Reconstruction* rec,
          SelfCalibrationState* state, BundleAdjustmentConfig* config) {
  SfmCamera& camera = rec->cameras.at(f.camera_id);
  CameraCalibrationState& s = state->cameras[f.camera_id];
  s.reason = f.why;
  if (camera.distortion_known || !f.focal_only) {
    // Without a known distortion the last checked intrinsics are held.
    camera.intrinsics = camera.distortion_known
                            ? camera.prior
                            : before.cameras.at(f.camera_id).intrinsics;
    s.status = Status::kHeld;
    config->constant_cameras.insert(f.camera_id);
  } else {
    camera.intrinsics.focal_px = camera.prior.focal_px;
    s.status = Status::kFocalHeld;
    config->focal_held_cameras.insert(f.camera_id);
  }
}

}  // namespace

BundleAdjustmentSummary BundleAdjustWithSelfCalibration(
    const SelfCalibrationOptions& calibration,
    const BundleAdjustmentOptions& options, BundleAdjustmentConfig config,
    Reconstruction* rec, SelfCalibrationState* state) {
  calibration.Check();
  if (!config.refine_intrinsics) return BundleAdjust(options, config, rec);
  const std::vector<int64_t> refined =
      ChooseRefinedCameras(calibration, *rec, state, &config);
  if (refined.empty()) return BundleAdjust(options, config, rec);
  const Reconstruction before = *rec;
  const BundleAdjustmentSummary first = BundleAdjust(options, config, rec);
  std::vector<Failure> failures;
  for (const int64_t id : refined) {
    CameraCalibrationState& s = state->cameras[id];
    const SfmCamera& camera = rec->cameras.at(id);
    const bool check_focal =
        s.status != Status::kPriorRejected && s.status != Status::kFocalHeld;
    const std::string physical = ImplausibleIntrinsics(camera, 0, false);
    const std::string focal = ImplausibleIntrinsics(
        camera, calibration.max_focal_change, check_focal);
    if (focal.empty()) {
      if (s.status == Status::kNotRefined) s.status = Status::kRefined;
      continue;
    }
    failures.push_back({id, focal, physical.empty()});
  }
  if (failures.empty()) return first;

  // Redo from the state before, the failed cameras held.
  Reconstruction refined_result = std::move(*rec);
  *rec = before;
  SelfCalibrationState refined_state = *state;
  for (const Failure& f : failures) Hold(f, before, rec, state, &config);
  const BundleAdjustmentSummary held = BundleAdjust(options, config, rec);
  const bool focal_only =
      std::all_of(failures.begin(), failures.end(),
                  [](const Failure& f) { return f.focal_only; });
  const bool data_disagree =
      focal_only &&
      held.final_rmse_px >
          first.final_rmse_px * (1 + calibration.held_rmse_tolerance);
  for (const Failure& f : failures) {
    const std::string line =
        data_disagree
            ? fmt::format(
                  "camera {}: {}, but holding the prior raises the "
                  "RMSE from {:.3f} to {:.3f} px: the prior is "
                  "wrong, the refined value is kept",
                  f.camera_id, f.why, first.final_rmse_px, held.final_rmse_px)
            : fmt::format(
                  "camera {}: {}; {} (RMSE {:.3f} px held, {:.3f} px "
                  "refined)",
                  f.camera_id, f.why,
                  CalibrationStatusName(state->cameras[f.camera_id].status),
                  held.final_rmse_px, first.final_rmse_px);
    spdlog::warn("self-calibration: {}", line);
    state->events.push_back(line);
  }
  if (!data_disagree) return held;
  *rec = std::move(refined_result);
  for (const Failure& f : failures) {
    refined_state.cameras[f.camera_id] = {Status::kPriorRejected, f.why};
  }
  refined_state.events = state->events;
  *state = std::move(refined_state);
  return first;
}

}  // namespace obsfm
