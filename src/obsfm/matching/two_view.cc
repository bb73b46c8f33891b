#include "obsfm/matching/two_view.h"

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <stdexcept>

namespace obsfm {
namespace {

std::vector<uchar> Mask(size_t n) { return std::vector<uchar>(n, 0); }

int Count(const std::vector<uchar>& mask) {
  int n = 0;
  for (uchar m : mask) n += m != 0;
  return n;
}

FeatureMatches Select(const FeatureMatches& matches,
                      const std::vector<uchar>& mask) {
  FeatureMatches out;
  for (size_t i = 0; i < matches.size(); ++i) {
    if (mask[i]) out.push_back(matches[i]);
  }
  return out;
}

}  // namespace

void VerificationOptions::Check() const {
  if (!(max_error > 0)) throw std::invalid_argument("max_error must be > 0");
  if (!(confidence > 0 && confidence < 1)) {
    throw std::invalid_argument("confidence must lie in (0, 1)");
  }
  if (min_num_inliers < 8)
    throw std::invalid_argument("min_num_inliers must be >= 8");
}

CameraIntrinsics IntrinsicsOf(const DbCamera& c) {
  CameraIntrinsics in;
  in.width = c.width;
  in.height = c.height;
  const auto& p = c.params;
  switch (c.model) {
    case 0:  // SIMPLE_PINHOLE f, cx, cy
    case 2:  // SIMPLE_RADIAL f, cx, cy, k
      in.focal_px = p.at(0);
      in.cx = p.at(1);
      in.cy = p.at(2);
      if (c.model == 2) in.k1 = p.at(3);
      break;
    case 1:  // PINHOLE fx, fy, cx, cy
    case 4:  // OPENCV fx, fy, cx, cy, k1, k2, p1, p2
    case 6:  // FULL_OPENCV ... k3, k4, k5, k6
      in.focal_px = 0.5 * (p.at(0) + p.at(1));
      in.cx = p.at(2);
      in.cy = p.at(3);
      if (c.model >= 4) {
        in.k1 = p.at(4);
        in.k2 = p.at(5);
        in.p1 = p.at(6);
        in.p2 = p.at(7);
      }
      if (c.model == 6) in.k3 = p.at(8);
      break;
    default:
      throw std::runtime_error("camera model " + std::to_string(c.model) +
                               " is not supported");
  }
  return in;
}

TwoViewGeometry EstimateTwoViewGeometry(
    const CameraIntrinsics& camera1, bool calibrated1,
    const FeatureKeypoints& keypoints1, const CameraIntrinsics& camera2,
    bool calibrated2, const FeatureKeypoints& keypoints2,
    const FeatureMatches& matches, const VerificationOptions& options) {
  options.Check();
  TwoViewGeometry g;
  const size_t n = matches.size();
  if (n < static_cast<size_t>(options.min_num_inliers)) {
    g.config = static_cast<int>(TwoViewConfig::kDegenerate);
    return g;
  }
  // Pixels (OpenCV's centre convention does not matter for F and H) and
  // undistorted normalised coordinates for E.
  std::vector<cv::Point2d> p1(n), p2(n), n1(n), n2(n);
  for (size_t i = 0; i < n; ++i) {
    const FeatureKeypoint& a = keypoints1.at(matches[i].idx1);
    const FeatureKeypoint& b = keypoints2.at(matches[i].idx2);
    p1[i] = {a.x, a.y};
    p2[i] = {b.x, b.y};
    const Eigen::Vector3d ra = camera1.PixelToRay({a.x, a.y});
    const Eigen::Vector3d rb = camera2.PixelToRay({b.x, b.y});
    n1[i] = {ra.x(), ra.y()};
    n2[i] = {rb.x(), rb.y()};
  }
  cv::UsacParams usac;
  usac.confidence = options.confidence;
  usac.maxIterations = options.max_num_trials;
  usac.threshold = options.max_error;

  std::vector<uchar> f_mask = Mask(n), h_mask = Mask(n), e_mask = Mask(n);
  cv::Mat F = cv::findFundamentalMat(p1, p2, f_mask, usac);
  const int f_inliers = F.empty() ? 0 : Count(f_mask);
  cv::Mat H = cv::findHomography(p1, p2, h_mask, usac);
  const int h_inliers = H.empty() ? 0 : Count(h_mask);
  int e_inliers = 0;
  cv::Mat E;
  if (calibrated1 && calibrated2) {
    const double f = 0.5 * (camera1.focal_px + camera2.focal_px);
    E = cv::findEssentialMat(n1, n2, 1.0, cv::Point2d(0, 0), cv::USAC_ACCURATE,
                             options.confidence, options.max_error / f,
                             options.max_num_trials, e_mask);
    if (!E.empty() && E.rows == 3) e_inliers = Count(e_mask);
  }

  const int epipolar = std::max(f_inliers, e_inliers);
  if (epipolar < options.min_num_inliers ||
      epipolar < options.min_inlier_ratio * n) {
    g.config = static_cast<int>(TwoViewConfig::kDegenerate);
    return g;
  }
  if (!F.empty()) cv::cv2eigen(F.rowRange(0, 3), g.F);
  if (!H.empty()) cv::cv2eigen(H, g.H);
  const bool planar = h_inliers > options.max_h_inlier_ratio * epipolar;
  // E must explain nearly what F does, or the calibration is off.
  if (e_inliers > 0 && e_inliers >= 0.9 * f_inliers) {
    cv::cv2eigen(E.rowRange(0, 3), g.E);
    cv::Mat R, t;
    std::vector<uchar> pose_mask = e_mask;
    cv::recoverPose(E.rowRange(0, 3), n1, n2, cv::Mat::eye(3, 3, CV_64F), R, t,
                    pose_mask);
    Eigen::Matrix3d r;
    Eigen::Vector3d tv;
    cv::cv2eigen(R, r);
    cv::cv2eigen(t, tv);
    const Eigen::Quaterniond q(r);
    g.qvec = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    g.tvec = tv;
    g.config = static_cast<int>(planar ? TwoViewConfig::kPlanarOrPanoramic
                                       : TwoViewConfig::kCalibrated);
    g.inlier_matches = Select(matches, e_mask);
  } else {
    g.config = static_cast<int>(planar ? TwoViewConfig::kPlanarOrPanoramic
                                       : TwoViewConfig::kUncalibrated);
    g.inlier_matches = Select(matches, f_mask);
  }
  return g;
}

}  // namespace obsfm
