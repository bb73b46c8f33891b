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

// COLMAP's watermark test: the inliers that lie in the border frames of
// both images, if one image translation explains most of all inliers, come
// from a mark printed on both images rather than from the scene.
bool IsWatermark(const CameraIntrinsics& camera1,
                 const std::vector<cv::Point2d>& points1,
                 const CameraIntrinsics& camera2,
                 const std::vector<cv::Point2d>& points2,
                 const std::vector<uchar>& inliers, int num_inliers,
                 const VerificationOptions& options) {
  auto in_border = [&](const CameraIntrinsics& c, const cv::Point2d& p) {
    const double b =
        options.watermark_border_size * std::hypot(c.width, c.height);
    return p.x < b || p.x > c.width - b || p.y < b || p.y > c.height - b;
  };
  std::vector<cv::Point2d> shifts;
  for (size_t i = 0; i < inliers.size(); ++i) {
    if (inliers[i] && in_border(camera1, points1[i]) &&
        in_border(camera2, points2[i])) {
      shifts.push_back(points2[i] - points1[i]);
    }
  }
  const double needed = options.watermark_min_inlier_ratio * num_inliers;
  if (shifts.size() < needed) return false;
  // Every border match proposes the translation (at most 500 proposals,
  // evenly spread); the best one's support decides.
  const double max_error2 = options.max_error * options.max_error;
  // A mark printed on the images stays where it is: COLMAP accepts any
  // shift, which flags the strip neighbours of a nadir UAV block (their
  // overlap is a border band moved by one translation) as watermarks.
  const double max_shift =
      options.watermark_max_shift * std::hypot(camera1.width, camera1.height);
  const size_t step = std::max<size_t>(1, shifts.size() / 500);
  size_t best = 0;
  for (size_t i = 0; i < shifts.size(); i += step) {
    if (std::hypot(shifts[i].x, shifts[i].y) > max_shift) continue;
    size_t support = 0;
    for (const cv::Point2d& s : shifts) {
      const cv::Point2d d = s - shifts[i];
      support += d.dot(d) <= max_error2;
    }
    best = std::max(best, support);
  }
  return best >= needed;
}

}  // namespace

void VerificationOptions::Check() const {
  if (!(max_error > 0)) throw std::invalid_argument("max_error must be > 0");
  if (!(confidence > 0 && confidence < 1)) {
    throw std::invalid_argument("confidence must lie in (0, 1)");
  }
  if (min_num_inliers < 8)
    throw std::invalid_argument("min_num_inliers must be >= 8");
  if (!(watermark_border_size >= 0 && watermark_border_size < 0.5)) {
    throw std::invalid_argument("watermark_border_size must lie in [0, 0.5)");
  }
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
    g.config = TwoViewConfig::kDegenerate;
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

  if (!F.empty()) cv::cv2eigen(F.rowRange(0, 3), g.F);
  if (!H.empty()) cv::cv2eigen(H, g.H);

  // COLMAP 3.8's choice (EstimateCalibratedTwoViewGeometry): E when it
  // explains nearly all that F does, else F, else H alone; planar or
  // panoramic when H explains most of the epipolar inliers; the mask of the
  // model with the most inliers.
  const int min_inliers = options.min_num_inliers;
  const std::vector<uchar>* best = nullptr;
  int best_count = 0;
  TwoViewConfig config = TwoViewConfig::kDegenerate;
  auto take = [&](const std::vector<uchar>& mask, int count) {
    best = &mask;
    best_count = count;
  };
  const bool use_e =
      e_inliers >= min_inliers && f_inliers > 0 &&
      static_cast<double>(e_inliers) / f_inliers > options.min_e_f_inlier_ratio;
  if (use_e || (f_inliers >= min_inliers)) {
    const int epipolar = use_e ? e_inliers : f_inliers;
    if (use_e && e_inliers >= f_inliers) {
      take(e_mask, e_inliers);
    } else {
      take(f_mask, f_inliers);
    }
    if (static_cast<double>(h_inliers) / epipolar >
        options.max_h_inlier_ratio) {
      config = TwoViewConfig::kPlanarOrPanoramic;
      if (h_inliers > best_count) take(h_mask, h_inliers);
    } else {
      config =
          use_e ? TwoViewConfig::kCalibrated : TwoViewConfig::kUncalibrated;
    }
  } else if (h_inliers >= min_inliers) {
    take(h_mask, h_inliers);
    config = TwoViewConfig::kPlanarOrPanoramic;
  }
  if (best == nullptr || best_count < min_inliers ||
      best_count < options.min_inlier_ratio * n) {
    g.config = TwoViewConfig::kDegenerate;
    return g;
  }
  g.inlier_matches = Select(matches, *best);
  if (options.detect_watermark &&
      IsWatermark(camera1, p1, camera2, p2, *best, best_count, options)) {
    config = TwoViewConfig::kWatermark;
  }
  g.config = config;

  // The relative pose cam2_from_cam1 from E (beyond COLMAP's matcher, which
  // leaves it empty), on E's inliers.
  if (use_e && config != TwoViewConfig::kWatermark) {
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
  }
  return g;
}

}  // namespace obsfm
