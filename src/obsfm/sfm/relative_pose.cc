#include "obsfm/sfm/relative_pose.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace obsfm {

std::vector<Rigid3d> RelativePoseHypotheses(const std::vector<cv::Point2d>& n1,
                                            const std::vector<cv::Point2d>& n2,
                                            double threshold) {
  std::vector<Rigid3d> out;
  if (n1.size() < 5 || n1.size() != n2.size()) return out;
  const cv::Mat eye = cv::Mat::eye(3, 3, CV_64F);
  std::vector<uchar> mask;
  const cv::Mat E =
      cv::findEssentialMat(n1, n2, eye, cv::RANSAC, 0.999, threshold, mask);
  if (E.empty() || E.rows != 3) return out;
  auto add = [&](const cv::Mat& R, const cv::Mat& t) {
    Eigen::Matrix3d r;
    Eigen::Vector3d tv;
    cv::cv2eigen(R, r);
    cv::cv2eigen(t, tv);
    if (!(tv.norm() > 0) || !r.allFinite() || !tv.allFinite()) return;
    out.push_back({Eigen::Quaterniond(r).normalized(), tv.normalized()});
  };
  cv::Mat R, t;
  cv::recoverPose(E, n1, n2, eye, R, t, mask);
  add(R, t);
  const cv::Mat H = cv::findHomography(n1, n2, cv::RANSAC, threshold);
  if (H.empty()) return out;
  std::vector<cv::Mat> rotations, translations, normals;
  cv::decomposeHomographyMat(H, eye, rotations, translations, normals);
  for (size_t i = 0; i < rotations.size(); ++i) {
    add(rotations[i], translations[i]);
  }
  return out;
}

}  // namespace obsfm
