#include "obsfm/sfm/estimators/relative_pose.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace obsfm {

std::vector<Rigid3d> RelativePoseHypotheses(const std::vector<cv::Point2d>& n1,
                                            const std::vector<cv::Point2d>& n2,
                                            double threshold,
                                            bool with_homography, int method) {
  std::vector<Rigid3d> out;
  if (n1.size() < 5 || n1.size() != n2.size()) return out;
  const cv::Mat eye = cv::Mat::eye(3, 3, CV_64F);
  std::vector<uchar> mask;
  const cv::Mat E =
      cv::findEssentialMat(n1, n2, eye, method, 0.999, threshold, mask);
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
  if (!with_homography) return out;
  const cv::Mat H = cv::findHomography(n1, n2, cv::RANSAC, threshold);
  if (H.empty()) return out;
  std::vector<cv::Mat> rotations, translations, normals;
  cv::decomposeHomographyMat(H, eye, rotations, translations, normals);
  for (size_t i = 0; i < rotations.size(); ++i) {
    add(rotations[i], translations[i]);
  }
  return out;
}

namespace {

Eigen::Matrix3d EssentialOf(const Rigid3d& pose) {
  const Eigen::Vector3d& t = pose.translation;
  Eigen::Matrix3d skew;
  skew << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  return skew * pose.rotation.toRotationMatrix();
}

// Signed Sampson distance of x2^T E x1 with E = [t]x R (Ceres order of the
// quaternion: w, x, y, z).
struct SampsonCost {
  SampsonCost(const Eigen::Vector2d& x1, const Eigen::Vector2d& x2)
      : x1(x1), x2(x2) {}

  template <typename T>
  bool operator()(const T* q, const T* t, T* residual) const {
    const T p1[3] = {T(x1.x()), T(x1.y()), T(1)};
    T r1[3];
    ceres::UnitQuaternionRotatePoint(q, p1, r1);
    // E x1 = t x (R x1); E^T x2 = R^T (x2 x t)... via the rotated ray.
    const T ex1[3] = {t[1] * r1[2] - t[2] * r1[1], t[2] * r1[0] - t[0] * r1[2],
                      t[0] * r1[1] - t[1] * r1[0]};
    const T p2[3] = {T(x2.x()), T(x2.y()), T(1)};
    const T x2_cross_t[3] = {p2[1] * t[2] - p2[2] * t[1],
                             p2[2] * t[0] - p2[0] * t[2],
                             p2[0] * t[1] - p2[1] * t[0]};
    const T q_inverse[4] = {q[0], -q[1], -q[2], -q[3]};
    T etx2[3];
    ceres::UnitQuaternionRotatePoint(q_inverse, x2_cross_t, etx2);
    const T num = p2[0] * ex1[0] + p2[1] * ex1[1] + p2[2] * ex1[2];
    const T den = ex1[0] * ex1[0] + ex1[1] * ex1[1] + etx2[0] * etx2[0] +
                  etx2[1] * etx2[1] + T(1e-18);
    residual[0] = num / ceres::sqrt(den);
    return true;
  }

  Eigen::Vector2d x1, x2;
};

}  // namespace

double SampsonDistance(const Rigid3d& pose, const Eigen::Vector2d& x1,
                       const Eigen::Vector2d& x2) {
  const Eigen::Matrix3d E = EssentialOf(pose);
  const Eigen::Vector3d a = x1.homogeneous(), b = x2.homogeneous();
  const Eigen::Vector3d ea = E * a, etb = E.transpose() * b;
  const double den = ea.head<2>().squaredNorm() + etb.head<2>().squaredNorm();
  return den > 0 ? std::abs(b.dot(ea)) / std::sqrt(den) : 1e9;
}

size_t RefineRelativePose(const std::vector<Eigen::Vector2d>& x1,
                          const std::vector<Eigen::Vector2d>& x2,
                          double threshold, Rigid3d* pose) {
  auto inliers = [&] {
    std::vector<size_t> in;
    for (size_t i = 0; i < x1.size(); ++i) {
      if (SampsonDistance(*pose, x1[i], x2[i]) <= threshold) in.push_back(i);
    }
    return in;
  };
  // Beyond a few hundred correspondences a relative pose gains little for
  // the averaging (the adjustments refine it): a spread subset is solved.
  constexpr size_t kMaxCorrespondences = 250;
  for (int round = 0; round < 2; ++round) {
    std::vector<size_t> in = inliers();
    if (in.size() < 5) return in.size();
    if (in.size() > kMaxCorrespondences) {
      std::vector<size_t> subset;
      for (size_t k = 0; k < kMaxCorrespondences; ++k) {
        subset.push_back(in[k * in.size() / kMaxCorrespondences]);
      }
      in = std::move(subset);
    }
    double q[4] = {pose->rotation.w(), pose->rotation.x(), pose->rotation.y(),
                   pose->rotation.z()};
    Eigen::Vector3d t = pose->translation.normalized();
    ceres::Problem problem;
    for (const size_t i : in) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<SampsonCost, 1, 4, 3>(
              new SampsonCost(x1[i], x2[i])),
          new ceres::CauchyLoss(threshold / 4), q, t.data());
    }
    problem.SetManifold(q, new ceres::QuaternionManifold());
    problem.SetManifold(t.data(), new ceres::SphereManifold<3>());
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = 25;
    options.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    const Eigen::Quaterniond r(q[0], q[1], q[2], q[3]);
    if (!r.coeffs().allFinite() || !t.allFinite()) break;
    pose->rotation = r.normalized();
    pose->translation = t.normalized();
  }
  return inliers().size();
}

}  // namespace obsfm
