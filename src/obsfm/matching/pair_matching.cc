#include "obsfm/matching/pair_matching.h"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

#include "obsfm/util/timer.h"

namespace obsfm {
namespace {

// The prior epipolar geometry of a pair, when both have prior poses that
// are not at one place.
std::optional<EpipolarGuide> PriorGuide(const ImageFeatures& a,
                                        const ImageFeatures& b,
                                        double max_angle_deg) {
  if (!a.prior || !b.prior) return std::nullopt;
  const Eigen::Matrix3d r =
      b.prior->cam_from_world * a.prior->cam_from_world.transpose();
  const Eigen::Vector3d t =
      b.prior->cam_from_world * (a.prior->center - b.prior->center);
  if (t.norm() < 0.01) return std::nullopt;
  const Eigen::Vector3d u = t.normalized();
  Eigen::Matrix3d tx;
  tx << 0, -u.z(), u.y(), u.z(), 0, -u.x(), -u.y(), u.x(), 0;
  EpipolarGuide guide;
  guide.E = tx * r;
  guide.points1 = a.normalized;
  guide.points2 = b.normalized;
  guide.max_distance = std::tan(max_angle_deg * M_PI / 180.0);
  return guide;
}

}  // namespace

std::shared_ptr<const ImageFeatures> MakeImageFeatures(
    FeatureKeypoints keypoints, FeatureDescriptors descriptors,
    const CameraIntrinsics& camera, bool calibrated,
    const std::optional<CameraPose>& prior) {
  auto f = std::make_shared<ImageFeatures>();
  f->keypoints = std::move(keypoints);
  f->descriptors = std::move(descriptors);
  f->camera = camera;
  f->calibrated = calibrated;
  f->prior = prior;
  if (prior) {
    f->normalized.reserve(f->keypoints.size());
    for (const FeatureKeypoint& k : f->keypoints) {
      f->normalized.push_back(camera.PixelToRay({k.x, k.y}).head<2>());
    }
  }
  return f;
}

void PairMatchingOptions::Check() const {
  verification.Check();
  if (!(guided_max_angle_deg > 0 && guided_max_angle_deg < 90)) {
    throw std::invalid_argument("guided_max_angle_deg must lie in (0, 90)");
  }
}

std::vector<MatchedPair> MatchAndVerify(
    const FeatureMatcher& matcher, const FeatureSource& source,
    const PairMatchingOptions& options,
    const std::vector<std::pair<int64_t, int64_t>>& pairs) {
  std::vector<std::shared_ptr<const ImageFeatures>> features;
  std::vector<std::optional<EpipolarGuide>> guides(pairs.size());
  std::vector<FeatureMatcher::Task> tasks;
  Timer read_timer;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const auto f1 = source(pairs[i].first);
    const auto f2 = source(pairs[i].second);
    if (options.guided_by_priors) {
      guides[i] = PriorGuide(*f1, *f2, options.guided_max_angle_deg);
    }
    tasks.push_back({pairs[i].first, pairs[i].second, &f1->descriptors,
                     &f2->descriptors, guides[i] ? &*guides[i] : nullptr});
    features.push_back(f1);
    features.push_back(f2);
  }
  const double read_share = read_timer.ElapsedSeconds() / pairs.size();
  Timer match_timer;
  std::vector<FeatureMatches> matches = matcher.MatchBatch(tasks);
  const double match_share = match_timer.ElapsedSeconds() / pairs.size();
  std::vector<MatchedPair> out;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const ImageFeatures& f1 = *features[2 * i];
    const ImageFeatures& f2 = *features[2 * i + 1];
    Timer verify_timer;
    MatchedPair m{{pairs[i].first, pairs[i].second, std::move(matches[i]), {}},
                  guides[i].has_value()};
    m.result.geometry = EstimateTwoViewGeometry(
        f1.camera, f1.calibrated, f1.keypoints, f2.camera, f2.calibrated,
        f2.keypoints, m.result.matches, options.verification);
    m.match_seconds = match_share;
    m.verify_seconds = verify_timer.ElapsedSeconds();
    m.read_seconds = read_share;
    m.seconds = match_share + m.verify_seconds;
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace obsfm
