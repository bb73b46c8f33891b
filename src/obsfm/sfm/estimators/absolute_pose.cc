#include "obsfm/sfm/estimators/absolute_pose.h"

#include <algorithm>
#include <cstdint>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace obsfm {
namespace {

constexpr uint64_t kRansacSeed = 0x853c49e6748fea9bULL;

// The correspondences as OpenCV takes them: points, and the pixels as
// undistorted normalised rays (x/z, y/z).
struct Normalised {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> rays;

  Normalised(const CameraIntrinsics& camera,
             const std::vector<Eigen::Vector2d>& pixels,
             const std::vector<Eigen::Vector3d>& points) {
    for (size_t i = 0; i < pixels.size(); ++i) {
      const Eigen::Vector3d ray = camera.PixelToRay(pixels[i]);
      object.emplace_back(points[i].x(), points[i].y(), points[i].z());
      rays.emplace_back(ray.x(), ray.y());
    }
  }
};

// Indices of the correspondences whose normalised ray the pose reprojects
// within `bound` (normalised units), in front of the camera.
std::vector<int> WithinBound(const Normalised& c, const Rigid3d& pose,
                             double bound) {
  std::vector<int> in;
  for (size_t i = 0; i < c.object.size(); ++i) {
    const Eigen::Vector3d x =
        pose * Eigen::Vector3d(c.object[i].x, c.object[i].y, c.object[i].z);
    if (!(x.z() > 0)) continue;
    const Eigen::Vector2d d(x.x() / x.z() - c.rays[i].x,
                            x.y() / x.z() - c.rays[i].y);
    if (d.norm() <= bound) in.push_back(static_cast<int>(i));
  }
  return in;
}

// Levenberg-Marquardt (OpenCV's) of the pose (rvec, tvec) on the chosen
// correspondences; empty when it ends not finite.
std::optional<Rigid3d> RefineOn(const Normalised& c,
                                const std::vector<int>& chosen, cv::Mat rvec,
                                cv::Mat tvec) {
  std::vector<cv::Point3d> in_object;
  std::vector<cv::Point2d> in_rays;
  for (const int i : chosen) {
    in_object.push_back(c.object[i]);
    in_rays.push_back(c.rays[i]);
  }
  cv::solvePnPRefineLM(in_object, in_rays, cv::Mat::eye(3, 3, CV_64F),
                       cv::noArray(), rvec, tvec);
  cv::Mat rm;
  cv::Rodrigues(rvec, rm);
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  cv::cv2eigen(rm, r);
  cv::cv2eigen(tvec, t);
  if (!r.allFinite() || !t.allFinite()) return std::nullopt;
  return Rigid3d{Eigen::Quaterniond(r).normalized(), t};
}

std::optional<Rigid3d> RefineOn(const Normalised& c,
                                const std::vector<int>& chosen,
                                const Rigid3d& pose) {
  cv::Mat rm, rvec, tvec;
  cv::eigen2cv(Eigen::Matrix3d(pose.rotation.toRotationMatrix()), rm);
  cv::Rodrigues(rm, rvec);
  cv::eigen2cv(pose.translation, tvec);
  return RefineOn(c, chosen, rvec, tvec);
}

}  // namespace

std::optional<Rigid3d> EstimateAbsolutePose(
    const CameraIntrinsics& camera, const std::vector<Eigen::Vector2d>& pixels,
    const std::vector<Eigen::Vector3d>& points, double max_error_px,
    size_t min_inliers, size_t* num_inliers) {
  if (num_inliers) *num_inliers = 0;
  if (pixels.size() != points.size() || pixels.size() < 4) return std::nullopt;
  const Normalised c(camera, pixels, points);
  const double threshold = max_error_px / camera.focal_px;
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  bool ok = false;
  // OpenCV's RANSAC draws from its thread's generator, whose state
  // depends on what ran on that thread before: seeded here, a pose depends
  // on its correspondences only.
  cv::theRNG().state = kRansacSeed;
  try {
    ok = cv::solvePnPRansac(c.object, c.rays, cv::Mat::eye(3, 3, CV_64F),
                            cv::noArray(), rvec, tvec, false, 2000, threshold,
                            0.9999, inliers, cv::SOLVEPNP_AP3P);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (num_inliers) *num_inliers = inliers.size();
  if (!ok || inliers.size() < min_inliers) return std::nullopt;
  return RefineOn(c, inliers, rvec, tvec);
}

std::optional<Rigid3d> RefineAbsolutePoseFrom(
    const CameraIntrinsics& camera, const std::vector<Eigen::Vector2d>& pixels,
    const std::vector<Eigen::Vector3d>& points, const Rigid3d& start,
    double max_error_px, size_t min_inliers, size_t* num_inliers) {
  if (num_inliers) *num_inliers = 0;
  if (pixels.size() != points.size() || pixels.size() < 4) return std::nullopt;
  const Normalised c(camera, pixels, points);
  const double final_bound = max_error_px / camera.focal_px;
  Rigid3d pose = start;
  for (double bound = std::max(0.2, final_bound);; bound *= 0.5) {
    bound = std::max(bound, final_bound);
    const std::vector<int> chosen = WithinBound(c, pose, bound);
    if (chosen.size() < 6) return std::nullopt;
    const std::optional<Rigid3d> refined = RefineOn(c, chosen, pose);
    if (!refined) return std::nullopt;
    pose = *refined;
    if (bound == final_bound) break;
  }
  const size_t n = WithinBound(c, pose, final_bound).size();
  if (num_inliers) *num_inliers = n;
  if (n < min_inliers) return std::nullopt;
  return pose;
}

}  // namespace obsfm
