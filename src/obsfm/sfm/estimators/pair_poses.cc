#include "obsfm/sfm/estimators/pair_poses.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <stdexcept>

#include "obsfm/sfm/estimators/relative_pose.h"
#include "obsfm/sfm/global/rotation_averaging.h"

namespace obsfm {

void PairPoseOptions::Check() const {
  if (!(max_error_px > 0) || min_inliers < 5 || !(twin_min_deg > 0) ||
      !(twin_check_deg >= 0)) {
    throw std::invalid_argument(
        "relative poses: max_error_px > 0, min_inliers >= 5, twin_min_deg > 0 "
        "and twin_check_deg >= 0 needed");
  }
}

std::optional<PairPose> EstimatePairPose(const Reconstruction& scene,
                                         const VerifiedPair& pair,
                                         const PairPoseOptions& options,
                                         bool use_priors,
                                         const Eigen::Quaterniond* target,
                                         double target_max_deg) {
  const SfmImage& image1 = scene.images.at(pair.image_id1);
  const SfmImage& image2 = scene.images.at(pair.image_id2);
  const CameraIntrinsics& k1 = scene.cameras.at(image1.camera_id).intrinsics;
  const CameraIntrinsics& k2 = scene.cameras.at(image2.camera_id).intrinsics;
  std::vector<cv::Point2d> n1, n2;
  std::vector<Eigen::Vector2d> e1, e2;
  for (const FeatureMatch& m : pair.inlier_matches) {
    const Eigen::Vector3d r1 = k1.PixelToRay(image1.points2D.at(m.idx1));
    const Eigen::Vector3d r2 = k2.PixelToRay(image2.points2D.at(m.idx2));
    e1.push_back(r1.head<2>());
    e2.push_back(r2.head<2>());
    n1.emplace_back(r1.x(), r1.y());
    n2.emplace_back(r2.x(), r2.y());
  }
  const double threshold =
      options.max_error_px / (0.5 * (k1.focal_px + k2.focal_px));
  // OpenCV's RANSAC draws from its thread's generator: seeded by the pair,
  // the poses do not depend on which thread took it.
  cv::theRNG().state =
      0x9e3779b97f4a7c15ULL ^ ImagePairId(pair.image_id1, pair.image_id2);
  // USAC's locally optimised RANSAC: fewer iterations than plain RANSAC
  // for the same poses after the refinement.
  const int method = cv::USAC_DEFAULT;
  // RANSAC scores every hypothesis on every correspondence: a spread
  // subset of them finds the pose as well (the refinement sees all).
  constexpr size_t kMaxRansac = 400;
  if (n1.size() > kMaxRansac) {
    std::vector<cv::Point2d> s1, s2;
    for (size_t k = 0; k < kMaxRansac; ++k) {
      s1.push_back(n1[k * n1.size() / kMaxRansac]);
      s2.push_back(n2[k * n2.size() / kMaxRansac]);
    }
    n1 = std::move(s1);
    n2 = std::move(s2);
  }
  std::vector<Rigid3d> hypotheses = RelativePoseHypotheses(
      n1, n2, threshold, /*with_homography=*/target != nullptr, method);
  if (hypotheses.empty()) return std::nullopt;

  PairPose pose;
  pose.cam2_from_cam1 = hypotheses[0];
  if (target) {
    double best_deg = 1e9;
    for (const Rigid3d& h : hypotheses) {
      const double deg = RotationAngleDeg(target->conjugate() * h.rotation);
      if (deg < best_deg) best_deg = deg, pose.cam2_from_cam1 = h;
    }
    pose.inliers = RefineRelativePose(e1, e2, threshold, &pose.cam2_from_cam1);
    const double deg =
        RotationAngleDeg(target->conjugate() * pose.cam2_from_cam1.rotation);
    if (deg > target_max_deg ||
        pose.inliers < static_cast<size_t>(options.min_inliers)) {
      return std::nullopt;
    }
    return pose;
  }
  pose.inliers = RefineRelativePose(e1, e2, threshold, &pose.cam2_from_cam1);
  if (use_priors && image1.prior_rotation && image2.prior_rotation) {
    // Over nearly planar ground the essential matrix's pose and a twin fit
    // the matches about as well (the homography's decompositions find
    // it): then the one closer to the priors' relative rotation.
    const Eigen::Quaterniond prior =
        *image2.prior_rotation * image1.prior_rotation->conjugate();
    auto prior_deg = [&](const Rigid3d& h) {
      return RotationAngleDeg(prior.conjugate() * h.rotation);
    };
    const Rigid3d essential = pose.cam2_from_cam1;
    const size_t essential_inliers = pose.inliers;
    double best_deg = prior_deg(essential);
    if (best_deg > options.twin_check_deg) {
      hypotheses = RelativePoseHypotheses(n1, n2, threshold, true, method);
    }
    for (size_t h = 1; h < hypotheses.size(); ++h) {
      if (RotationAngleDeg(essential.rotation.conjugate() *
                           hypotheses[h].rotation) < options.twin_min_deg ||
          prior_deg(hypotheses[h]) >= best_deg) {
        continue;
      }
      Rigid3d twin = hypotheses[h];
      const size_t twin_inliers = RefineRelativePose(e1, e2, threshold, &twin);
      if (RotationAngleDeg(essential.rotation.conjugate() * twin.rotation) <
              options.twin_min_deg ||
          twin_inliers < 0.95 * essential_inliers ||
          prior_deg(twin) >= best_deg) {
        continue;
      }
      best_deg = prior_deg(twin);
      pose.cam2_from_cam1 = twin;
      pose.inliers = twin_inliers;
      pose.from_prior = true;
    }
  }
  if (pose.inliers < static_cast<size_t>(options.min_inliers)) {
    return std::nullopt;
  }
  return pose;
}

bool AlignRotationsToGnss(const Reconstruction& scene,
                          const std::vector<const PairPose*>& pairs,
                          const std::vector<VerifiedPair>& verified,
                          std::map<int64_t, Eigen::Quaterniond>* rotations,
                          size_t* used, double* rms_deg) {
  std::vector<Eigen::Vector3d> frame, world;
  for (const PairPose* p : pairs) {
    const VerifiedPair& pair = verified[p->pair];
    const auto& c1 = scene.images.at(pair.image_id1).prior_center;
    const auto& c2 = scene.images.at(pair.image_id2).prior_center;
    if (!c1 || !c2 || !rotations->count(pair.image_id2)) continue;
    const Eigen::Vector3d baseline = *c2 - *c1;
    const Eigen::Vector3d sigma = scene.images.at(pair.image_id1).prior_sigma;
    if (baseline.norm() < 5 * sigma.norm()) continue;
    world.push_back(baseline.normalized());
    frame.push_back(-(rotations->at(pair.image_id2).conjugate() *
                      p->cam2_from_cam1.translation)
                         .normalized());
  }
  if (world.size() < 10) return false;
  std::vector<bool> in(world.size(), true);
  Eigen::Matrix3d world_from_frame = Eigen::Matrix3d::Identity();
  for (int round = 0; round < 3; ++round) {
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < world.size(); ++i) {
      if (in[i]) m += world[i] * frame[i].transpose();
    }
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(
        m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
    d(2, 2) =
        (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
    world_from_frame = svd.matrixU() * d * svd.matrixV().transpose();
    double s2 = 0;
    *used = 0;
    for (size_t i = 0; i < world.size(); ++i) {
      const double deg =
          std::acos(std::clamp(world[i].dot(world_from_frame * frame[i]), -1.0,
                               1.0)) *
          180 / M_PI;
      in[i] = deg <= 20;
      if (in[i]) s2 += deg * deg, ++*used;
    }
    *rms_deg = *used ? std::sqrt(s2 / *used) : 0;
  }
  if (*used < 10) return false;
  const Eigen::Quaterniond frame_from_world(world_from_frame.transpose());
  for (auto& [id, q] : *rotations) q = (q * frame_from_world).normalized();
  return true;
}

}  // namespace obsfm
