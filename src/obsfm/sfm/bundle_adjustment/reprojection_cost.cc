#include "obsfm/sfm/bundle_adjustment/reprojection_cost.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace obsfm {
namespace {

using RowMajor2x3 = Eigen::Matrix<double, 2, 3, Eigen::RowMajor>;

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// Rotation of a unit quaternion (w, v) as a matrix and applied to a point
// by X + 2w (v x X) + 2 v x (v x X), the polynomial whose derivative we take.
struct QuaternionRotation {
  double w;
  Eigen::Vector3d v;

  Eigen::Vector3d Apply(const Eigen::Vector3d& X) const {
    const Eigen::Vector3d c = v.cross(X);
    return X + 2 * w * c + 2 * v.cross(c);
  }
  Eigen::Matrix3d Matrix() const {
    return Eigen::Quaterniond(w, v.x(), v.y(), v.z()).toRotationMatrix();
  }
  // d Apply(X) / d(w, v): 3 x 4.
  Eigen::Matrix<double, 3, 4> Derivative(const Eigen::Vector3d& X) const {
    Eigen::Matrix<double, 3, 4> d;
    d.col(0) = 2 * v.cross(X);
    d.rightCols<3>() =
        -2 * w * Skew(X) + 2 * (v.dot(X) * Eigen::Matrix3d::Identity() +
                                v * X.transpose() - 2 * X * v.transpose());
    return d;
  }
};

// The pixel of camera-frame point x against the observation; for each
// non-null pointer the derivatives by the intrinsics (2 x kNumCameraParams)
// and by x (2 x 3), row-major. False (and a large residual, zero
// derivatives) at or behind the camera.
bool ProjectCameraPoint(const double* camera, const Eigen::Vector3d& x,
                        const double* observed, double* residual,
                        double* d_camera, RowMajor2x3* d_x) {
  if (x.z() <= 1e-12) {
    residual[0] = residual[1] = 1e6;
    if (d_camera) Eigen::Map<Eigen::Matrix<double, 2, 8>>(d_camera).setZero();
    return false;
  }
  const double a = x.x() / x.z(), b = x.y() / x.z();
  const double f = camera[kFocal], k1 = camera[kK1], k2 = camera[kK2],
               k3 = camera[kK3], p1 = camera[kP1], p2 = camera[kP2];
  const double r2 = a * a + b * b;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = a * radial + 2 * p1 * a * b + p2 * (r2 + 2 * a * a);
  const double yd = b * radial + p1 * (r2 + 2 * b * b) + 2 * p2 * a * b;
  residual[0] = f * xd + camera[kCx] - observed[0];
  residual[1] = f * yd + camera[kCy] - observed[1];

  if (d_camera) {
    Eigen::Map<Eigen::Matrix<double, 2, kNumCameraParams, Eigen::RowMajor>> J(
        d_camera);
    J.col(kFocal) << xd, yd;
    J.col(kCx) << 1, 0;
    J.col(kCy) << 0, 1;
    J.col(kK1) << f * a * r2, f * b * r2;
    J.col(kK2) << f * a * r2 * r2, f * b * r2 * r2;
    J.col(kK3) << f * a * r2 * r2 * r2, f * b * r2 * r2 * r2;
    J.col(kP1) << f * 2 * a * b, f * (r2 + 2 * b * b);
    J.col(kP2) << f * (r2 + 2 * a * a), f * 2 * a * b;
  }
  if (!d_x) return true;
  // Distortion, then the perspective division.
  const double d_radial = k1 + r2 * (2 * k2 + 3 * k3 * r2);
  const double cross = 2 * a * b * d_radial + 2 * p1 * a + 2 * p2 * b;
  Eigen::Matrix2d distortion;
  distortion << radial + 2 * a * a * d_radial + 2 * p1 * b + 6 * p2 * a, cross,
      cross, radial + 2 * b * b * d_radial + 6 * p1 * b + 2 * p2 * a;
  RowMajor2x3 division;
  division << 1, 0, -a, 0, 1, -b;
  *d_x = (f / x.z()) * distortion * division;
  return true;
}

using RowMajor2x8 = Eigen::Matrix<double, 2, kNumCameraParams, Eigen::RowMajor>;
using RowMajor2x6 = Eigen::Matrix<double, 2, kMotionParams, Eigen::RowMajor>;

// z = Exp(w t) (x0 - d t) of a point x0 in a moving camera, and its
// derivatives by x0, by the motion (w, d) and by t.
struct MovedPoint {
  Eigen::Vector3d z;
  Eigen::Matrix3d by_x0;
  Eigen::Matrix<double, 3, kMotionParams> by_motion;
  Eigen::Vector3d by_t;

  MovedPoint(const double* motion, const Eigen::Vector3d& x0, double t) {
    const Eigen::Vector3d w(motion[0], motion[1], motion[2]);
    const Eigen::Vector3d d(motion[3], motion[4], motion[5]);
    const Eigen::Vector3d theta = w * t;
    const double angle = theta.norm();
    const Eigen::Matrix3d M = TurnAtTime(motion, t);
    const Eigen::Vector3d y = x0 - d * t;
    z = M * y;
    by_x0 = M;
    // d(Exp(theta) y)/d theta = -[Exp(theta) y]x J_l(theta), the rotation's
    // left Jacobian; theta = w t.
    const Eigen::Matrix3d S = Skew(theta);
    Eigen::Matrix3d left = Eigen::Matrix3d::Identity();
    if (angle > 1e-6) {
      left += (1 - std::cos(angle)) / (angle * angle) * S +
              (angle - std::sin(angle)) / (angle * angle * angle) * S * S;
    } else {
      left += 0.5 * S;
    }
    by_motion.leftCols<3>() = -t * Skew(z) * left;
    by_motion.rightCols<3>() = -t * M;
    by_t = w.cross(z) - M * d;
  }
};

}  // namespace

bool RollingShutterReprojectionCost::Evaluate(double const* const* parameters,
                                              double* residuals,
                                              double** jacobians) const {
  const double* camera = parameters[0];
  const double* pose = parameters[1];
  const double* motion = parameters[2];
  const double* point = parameters[3];
  const QuaternionRotation rotation{pose[0], {pose[1], pose[2], pose[3]}};
  const Eigen::Vector3d X(point[0], point[1], point[2]);
  const Eigen::Vector3d x0 =
      rotation.Apply(X) + Eigen::Vector3d(pose[4], pose[5], pose[6]);
  const bool wants = jacobians != nullptr;
  auto fail = [&]() {
    residuals[0] = residuals[1] = 1e6;
    for (int b = 0; wants && b < 4; ++b) {
      static constexpr int kSizes[4] = {kNumCameraParams, kPoseParams,
                                        kMotionParams, 3};
      if (jacobians[b])
        std::fill(jacobians[b], jacobians[b] + 2 * kSizes[b], 0.0);
    }
    return true;
  };
  // The step: projected at the observed row's time, the point lands on row
  // y0, read at t1.
  const double rate = readout_s_ / height_;  // dt / d row
  const MovedPoint at_t0(motion, x0,
                         RowTime(observed_[1], height_, readout_s_));
  double r0[2];
  RowMajor2x8 d0_camera;
  RowMajor2x3 d0_z;
  if (!ProjectCameraPoint(camera, at_t0.z, observed_.data(), r0,
                          wants ? d0_camera.data() : nullptr,
                          wants ? &d0_z : nullptr)) {
    return fail();
  }
  const double y0 = r0[1] + observed_[1];
  const MovedPoint at_t1(motion, x0, RowTime(y0, height_, readout_s_));
  RowMajor2x8 d_camera;
  RowMajor2x3 d_z;
  if (!ProjectCameraPoint(camera, at_t1.z, observed_.data(), residuals,
                          wants ? d_camera.data() : nullptr,
                          wants ? &d_z : nullptr)) {
    return fail();
  }
  if (!wants) return true;
  // t1 moves with y0: the chain through it.
  const Eigen::Vector2d by_t1 = d_z * at_t1.by_t;
  const Eigen::Matrix<double, 1, 3> y0_by_z = d0_z.row(1);
  const Eigen::Matrix<double, 2, 3> by_x0 =
      d_z * at_t1.by_x0 + rate * by_t1 * (y0_by_z * at_t0.by_x0);
  if (jacobians[0]) {
    Eigen::Map<RowMajor2x8> J(jacobians[0]);
    J = d_camera + rate * by_t1 * d0_camera.row(1);
  }
  if (jacobians[1]) {
    Eigen::Map<Eigen::Matrix<double, 2, kPoseParams, Eigen::RowMajor>> J(
        jacobians[1]);
    J.leftCols<4>() = by_x0 * rotation.Derivative(X);
    J.rightCols<3>() = by_x0;
  }
  if (jacobians[2]) {
    Eigen::Map<RowMajor2x6> J(jacobians[2]);
    J = d_z * at_t1.by_motion + rate * by_t1 * (y0_by_z * at_t0.by_motion);
  }
  if (jacobians[3]) {
    Eigen::Map<RowMajor2x3> J(jacobians[3]);
    J = by_x0 * rotation.Matrix();
  }
  return true;
}

void EvaluateReprojection(const double* camera, const double* pose,
                          const double* point, const double* observed,
                          double* residual, double* d_camera, double* d_pose,
                          double* d_point) {
  const QuaternionRotation rotation{pose[0], {pose[1], pose[2], pose[3]}};
  const Eigen::Vector3d X(point[0], point[1], point[2]);
  const Eigen::Vector3d x =
      rotation.Apply(X) + Eigen::Vector3d(pose[4], pose[5], pose[6]);
  RowMajor2x3 d_x;
  const bool wants_x = d_pose || d_point;
  if (!ProjectCameraPoint(camera, x, observed, residual, d_camera,
                          wants_x ? &d_x : nullptr)) {
    if (d_pose) Eigen::Map<Eigen::Matrix<double, 2, 7>>(d_pose).setZero();
    if (d_point) Eigen::Map<Eigen::Matrix<double, 2, 3>>(d_point).setZero();
    return;
  }
  if (d_pose) {
    Eigen::Map<Eigen::Matrix<double, 2, kPoseParams, Eigen::RowMajor>> J(
        d_pose);
    J.leftCols<4>() = d_x * rotation.Derivative(X);
    J.rightCols<3>() = d_x;
  }
  if (d_point) {
    Eigen::Map<RowMajor2x3> J(d_point);
    J = d_x * rotation.Matrix();
  }
}

bool ReprojectionCost::Evaluate(double const* const* parameters,
                                double* residuals, double** jacobians) const {
  EvaluateReprojection(
      parameters[0], parameters[1], parameters[2], observed_.data(), residuals,
      jacobians ? jacobians[0] : nullptr, jacobians ? jacobians[1] : nullptr,
      jacobians ? jacobians[2] : nullptr);
  return true;
}

bool FixedCameraReprojectionCost::Evaluate(double const* const* parameters,
                                           double* residuals,
                                           double** jacobians) const {
  EvaluateReprojection(camera_.data(), parameters[0], parameters[1],
                       observed_.data(), residuals, nullptr,
                       jacobians ? jacobians[0] : nullptr,
                       jacobians ? jacobians[1] : nullptr);
  return true;
}

FixedPoseReprojectionCost::FixedPoseReprojectionCost(
    double x, double y, const std::array<double, kNumCameraParams>& camera,
    const std::array<double, kPoseParams>& pose)
    : observed_{x, y}, camera_(camera) {
  Eigen::Map<Eigen::Matrix3d>(rotation_.data()) =
      Eigen::Quaterniond(pose[0], pose[1], pose[2], pose[3])
          .normalized()
          .toRotationMatrix();
  translation_ = {pose[4], pose[5], pose[6]};
}

bool FixedPoseReprojectionCost::Evaluate(double const* const* parameters,
                                         double* residuals,
                                         double** jacobians) const {
  const Eigen::Map<const Eigen::Matrix3d> R(rotation_.data());
  const Eigen::Vector3d x =
      R * Eigen::Map<const Eigen::Vector3d>(parameters[0]) +
      Eigen::Map<const Eigen::Vector3d>(translation_.data());
  double* d_point = jacobians ? jacobians[0] : nullptr;
  RowMajor2x3 d_x;
  if (!ProjectCameraPoint(camera_.data(), x, observed_.data(), residuals,
                          nullptr, d_point ? &d_x : nullptr)) {
    if (d_point) Eigen::Map<RowMajor2x3>(d_point).setZero();
    return true;
  }
  if (d_point) {
    Eigen::Map<RowMajor2x3> J(d_point);
    J = d_x * R;
  }
  return true;
}

}  // namespace obsfm
