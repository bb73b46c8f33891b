#include "obsfm/sfm/estimators/absolute_pose.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace obsfm {

std::optional<Rigid3d> EstimateAbsolutePose(
    const CameraIntrinsics& camera, const std::vector<Eigen::Vector2d>& pixels,
    const std::vector<Eigen::Vector3d>& points, double max_error_px,
    size_t min_inliers, size_t* num_inliers) {
  if (num_inliers) *num_inliers = 0;
  if (pixels.size() != points.size() || pixels.size() < 4) return std::nullopt;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> normalised;
  for (size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector3d ray = camera.PixelToRay(pixels[i]);
    object.emplace_back(points[i].x(), points[i].y(), points[i].z());
    normalised.emplace_back(ray.x(), ray.y());
  }
  const double threshold = max_error_px / camera.focal_px;
  const cv::Mat eye = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  bool ok = false;
  try {
    ok = cv::solvePnPRansac(object, normalised, eye, cv::noArray(), rvec, tvec,
                            false, 2000, threshold, 0.9999, inliers,
                            cv::SOLVEPNP_AP3P);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (num_inliers) *num_inliers = inliers.size();
  if (!ok || inliers.size() < min_inliers) return std::nullopt;
  std::vector<cv::Point3d> in_object;
  std::vector<cv::Point2d> in_normalised;
  for (const int i : inliers) {
    in_object.push_back(object[i]);
    in_normalised.push_back(normalised[i]);
  }
  cv::solvePnPRefineLM(in_object, in_normalised, eye, cv::noArray(), rvec,
                       tvec);
  cv::Mat rm;
  cv::Rodrigues(rvec, rm);
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  cv::cv2eigen(rm, r);
  cv::cv2eigen(tvec, t);
  if (!r.allFinite() || !t.allFinite()) return std::nullopt;
  return Rigid3d{Eigen::Quaterniond(r).normalized(), t};
}

}  // namespace obsfm
