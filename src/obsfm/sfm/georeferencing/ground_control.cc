#include "obsfm/sfm/georeferencing/ground_control.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "obsfm/sfm/estimators/triangulation.h"
#include "obsfm/sfm/georeferencing/georeference.h"

namespace obsfm {

std::optional<Eigen::Vector3d> TriangulateGcp(const Reconstruction& rec,
                                              const GroundControlPoint& gcp) {
  std::vector<Rigid3d> poses;
  std::vector<Eigen::Vector2d> rays;
  for (const auto& [image_id, pixel] : gcp.observations) {
    auto it = rec.images.find(image_id);
    if (it == rec.images.end() || !it->second.registered) continue;
    // A rolling-shutter image's ray from its pose when the row was read.
    poses.push_back(rec.CamFromWorldAtRow(it->second, pixel.y()));
    rays.push_back(rec.cameras.at(it->second.camera_id)
                       .intrinsics.PixelToRay(pixel)
                       .head<2>());
  }
  if (poses.size() < 2) return std::nullopt;
  return TriangulateDlt(poses, rays);
}

namespace {

// How far the oriented cameras lie from their GNSS positions, in units of
// the priors' sigmas (RMS over images and axes), after the mean offset is
// taken out: a GNSS bias (barometric heights, another datum) is what ground
// control corrects, a camera pulled away from the others is not. Nullopt
// without two images with priors.
std::optional<double> SpreadFromPriors(const Reconstruction& rec) {
  std::vector<Eigen::Vector3d> offsets, sigmas;
  for (const auto& [id, image] : rec.images) {
    if (!image.registered || !image.prior_center) continue;
    offsets.push_back(image.Center() - *image.prior_center);
    sigmas.push_back(image.prior_sigma);
  }
  if (offsets.size() < 2) return std::nullopt;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& o : offsets) mean += o;
  mean /= static_cast<double>(offsets.size());
  double sum = 0;
  for (size_t i = 0; i < offsets.size(); ++i) {
    sum += (offsets[i] - mean).cwiseQuotient(sigmas[i]).squaredNorm();
  }
  return std::sqrt(sum / (3.0 * offsets.size()));
}

}  // namespace

void GroundControlOptions::Check() const {
  if (!(sigma_xy_m > 0) || !(sigma_z_m > 0)) {
    throw std::invalid_argument(
        "ground control sigmas (--gcp-sigma-xy, --gcp-sigma-z) must be > 0");
  }
  ba.Check();
}

namespace {

// BA with the control points; with the GNSS priors in it too, rolled back
// when it leaves the cameras far beyond their sigmas from their GNSS
// positions (control that cannot be true, as four points in one place,
// pulls the whole block onto them).
void AdjustOrRollBack(const GroundControlOptions& options,
                      std::vector<ControlPointBlock>& blocks,
                      Reconstruction* rec, SelfCalibrationState* calibration,
                      GroundControlReport* report) {
  const bool with_gnss = options.ba.use_position_priors;
  const std::optional<double> before =
      with_gnss ? SpreadFromPriors(*rec) : std::nullopt;
  SelfCalibrationState fresh;
  SelfCalibrationState* state = calibration ? calibration : &fresh;
  const Reconstruction kept = before ? *rec : Reconstruction();
  const SelfCalibrationState kept_state = *state;
  BundleAdjustmentConfig config;
  for (const int64_t id : rec->RegisteredImageIds()) {
    config.variable_images.insert(id);
  }
  config.refine_intrinsics = true;
  config.control_points = &blocks;
  report->ba = BundleAdjustWithSelfCalibration(options.calibration, options.ba,
                                               config, rec, state);
  report->adjusted = true;
  const std::optional<double> after = before ? SpreadFromPriors(*rec) : before;
  report->gnss_spread_sigmas = {before.value_or(0), after.value_or(0)};
  if (!before || !after ||
      *after <= std::max(kMaxGnssSpreadSigmas, 2 * *before)) {
    return;
  }
  *rec = kept;
  *state = kept_state;
  report->adjusted = false;
  report->rolled_back = true;
  report->warnings.push_back(fmt::format(
      "ground control: the adjusted cameras lie {:.1f} sigma (RMS, a common "
      "shift allowed) from their GNSS positions, {:.1f} before: the control "
      "points disagree with the GNSS far beyond their sigmas (coordinates, "
      "CRS or heights wrong, or points given one position?); the adjustment "
      "is rolled back and the model stays in the GNSS frame",
      *after, *before));
}

}  // namespace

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
    AdjustOrRollBack(options, blocks, rec, calibration, &report);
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
