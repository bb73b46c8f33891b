#include "obsfm/sfm/model_comparison.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "obsfm/sfm/georeferencing/georeference.h"

namespace obsfm {
namespace {

// Reference centres on a line (one strip, the rig's cameras at one
// position) fix the similarity but for its turn about the line: that from
// the rotations (on a synthetic 150-image strip the centres alone left it
// 178 deg off).
void ResolveTurnAboutLine(const std::vector<const PoseSample*>& ref,
                          const std::vector<const PoseSample*>& est,
                          const std::vector<Eigen::Vector3d>& ref_centers,
                          Sim3d* sim) {
  const PointSpread spread = SpreadOf(ref_centers);
  if (spread.rms[1] >= 0.01 * spread.rms[0]) return;
  std::vector<Eigen::Quaterniond> cam_from_estimate, cam_from_reference;
  for (size_t i = 0; i < ref.size(); ++i) {
    cam_from_estimate.push_back(est[i]->cam_from_world);
    cam_from_reference.push_back(ref[i]->cam_from_world);
  }
  const Sim3d turn = TurnAboutLine(
      spread.axis,
      TwistTowardsRotations(sim->rotation, spread.axis, cam_from_estimate,
                            cam_from_reference),
      spread.centroid);
  sim->rotation = (turn.rotation * sim->rotation).normalized();
  sim->translation = turn * sim->translation;
}

}  // namespace

PoseComparison ComparePoses(const std::map<std::string, PoseSample>& reference,
                            const std::map<std::string, PoseSample>& estimate,
                            bool align) {
  std::vector<const PoseSample*> ref, est;
  for (const auto& [name, pose] : reference) {
    const auto it = estimate.find(name);
    if (it == estimate.end()) continue;
    ref.push_back(&pose);
    est.push_back(&it->second);
  }
  if (ref.size() < 3) {
    throw std::invalid_argument("fewer than 3 common images to compare");
  }
  std::vector<Eigen::Vector3d> cr, ce;
  for (size_t i = 0; i < ref.size(); ++i) {
    cr.push_back(ref[i]->center);
    ce.push_back(est[i]->center);
  }
  PoseComparison c;
  c.common_images = ref.size();
  if (align) {
    c.reference_from_estimate = EstimateSim3(ce, cr);
    ResolveTurnAboutLine(ref, est, cr, &c.reference_from_estimate);
  }
  const Sim3d& sim = c.reference_from_estimate;
  double c2 = 0, r2 = 0;
  Eigen::Vector3d lo = cr[0], hi = cr[0];
  for (size_t i = 0; i < ref.size(); ++i) {
    const double d = (sim * ce[i] - cr[i]).norm();
    c2 += d * d;
    c.position_max = std::max(c.position_max, d);
    lo = lo.cwiseMin(cr[i]);
    hi = hi.cwiseMax(cr[i]);
    // The estimate's rotation in the reference frame.
    const Eigen::Quaterniond aligned =
        est[i]->cam_from_world * sim.rotation.conjugate();
    const double angle =
        Eigen::AngleAxisd(ref[i]->cam_from_world * aligned.conjugate())
            .angle() *
        180.0 / M_PI;
    r2 += angle * angle;
    c.rotation_max_deg = std::max(c.rotation_max_deg, angle);
  }
  c.position_rmse = std::sqrt(c2 / ref.size());
  c.rotation_rmse_deg = std::sqrt(r2 / ref.size());
  c.reference_extent = (hi - lo).maxCoeff();
  return c;
}

std::map<std::string, PoseSample> PoseSamplesOf(const Reconstruction& model) {
  std::map<std::string, PoseSample> out;
  for (const auto& [id, image] : model.images) {
    if (!image.registered) continue;
    out[image.name] = {image.cam_from_world.rotation, image.Center()};
  }
  return out;
}

}  // namespace obsfm
