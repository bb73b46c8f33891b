#include "obsfm/sfm/ground_control.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "obsfm/sfm/georeference.h"
#include "obsfm/sfm/triangulation.h"

namespace obsfm {

std::optional<Eigen::Vector3d> TriangulateGcp(const Reconstruction& rec,
                                              const GroundControlPoint& gcp) {
  std::vector<Rigid3d> poses;
  std::vector<Eigen::Vector2d> rays;
  for (const auto& [image_id, pixel] : gcp.observations) {
    auto it = rec.images.find(image_id);
    if (it == rec.images.end() || !it->second.registered) continue;
    poses.push_back(it->second.cam_from_world);
    rays.push_back(rec.cameras.at(it->second.camera_id)
                       .intrinsics.PixelToRay(pixel)
                       .head<2>());
  }
  if (poses.size() < 2) return std::nullopt;
  return TriangulateDlt(poses, rays);
}

void GroundControlOptions::Check() const {
  if (!(sigma_xy_m > 0) || !(sigma_z_m > 0)) {
    throw std::invalid_argument(
        "ground control sigmas (--gcp-sigma-xy, --gcp-sigma-z) must be > 0");
  }
  ba.Check();
}

GroundControlReport AdjustWithGroundControl(
    const GroundControlOptions& options, bool model_in_gcp_frame,
    const std::vector<GroundControlPoint>& gcps, Reconstruction* rec,
    SelfCalibrationState* calibration) {
  options.Check();
  GroundControlReport report;
  // Control points the images can place.
  std::vector<const GroundControlPoint*> control;
  std::vector<Eigen::Vector3d> model_xyz;
  for (const GroundControlPoint& g : gcps) {
    if (g.check) continue;
    const auto x = TriangulateGcp(*rec, g);
    if (!x) {
      report.warnings.push_back(fmt::format(
          "control point {} (line {}) is seen in fewer than two oriented "
          "images: not used",
          g.name, g.line));
      continue;
    }
    control.push_back(&g);
    model_xyz.push_back(*x);
  }
  if (!model_in_gcp_frame) {
    if (control.size() < 3) {
      report.warnings.push_back(
          "fewer than three usable control points and no GNSS: the model "
          "cannot be put in the GCP frame");
      return report;
    }
    std::vector<Eigen::Vector3d> known;
    for (const auto* g : control) known.push_back(g->known);
    // Points on a line (along a road) fix no turn about it: within a
    // degree it takes this spread across at their sigma.
    const double across_m =
        std::max(options.sigma_xy_m, options.sigma_z_m) / std::tan(M_PI / 180);
    const PointSpread spread = SpreadOf(known);
    if (spread.rms[1] < across_m) {
      report.warnings.push_back(fmt::format(
          "the {} usable control points lie {:.2f} m RMS about a line (a turn "
          "about it within 1 deg needs {:.2f} m at their sigma) and there is "
          "no GNSS: the model cannot be put in the GCP frame",
          control.size(), spread.rms[1], across_m));
      return report;
    }
    const Sim3d sim = EstimateSim3(model_xyz, known);
    rec->Transform(sim);
    for (Eigen::Vector3d& x : model_xyz) x = sim * x;
  }
  std::vector<ControlPointBlock> blocks;
  for (size_t i = 0; i < control.size(); ++i) {
    ControlPointBlock b;
    b.xyz = model_xyz[i];
    b.known = control[i]->known;
    b.sigma = {options.sigma_xy_m, options.sigma_xy_m, options.sigma_z_m};
    b.observations = control[i]->observations;
    blocks.push_back(std::move(b));
  }
  if (!blocks.empty()) {
    BundleAdjustmentConfig config;
    for (const int64_t id : rec->RegisteredImageIds()) {
      config.variable_images.insert(id);
    }
    config.refine_intrinsics = true;
    config.control_points = &blocks;
    SelfCalibrationState fresh;
    report.ba = BundleAdjustWithSelfCalibration(
        options.calibration, options.ba, config, rec,
        calibration ? calibration : &fresh);
    report.adjusted = true;
  }
  // Residuals from the refined cameras.
  Eigen::Vector3d control2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d check2 = Eigen::Vector3d::Zero();
  for (const GroundControlPoint& g : gcps) {
    GcpResidual r;
    r.known = g.known;
    r.name = g.name;
    r.check = g.check;
    for (const auto& [image_id, pixel] : g.observations) {
      auto it = rec->images.find(image_id);
      r.observations += it != rec->images.end() && it->second.registered;
    }
    const auto x = TriangulateGcp(*rec, g);
    if (x) {
      r.measured = true;
      r.residual = *x - g.known;
      if (g.check) {
        check2 += r.residual.cwiseAbs2();
        ++report.check_used;
      } else {
        control2 += r.residual.cwiseAbs2();
        ++report.control_used;
      }
    } else if (g.check) {
      report.warnings.push_back(fmt::format(
          "check point {} (line {}) is seen in fewer than two oriented "
          "images: not measured",
          g.name, g.line));
    }
    report.residuals.push_back(r);
  }
  if (report.control_used) {
    report.control_rmse_m = (control2 / report.control_used).cwiseSqrt();
  }
  if (report.check_used) {
    report.check_rmse_m = (check2 / report.check_used).cwiseSqrt();
  }
  return report;
}

}  // namespace obsfm
