#include "obsfm/sfm/estimators/relative_pose.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace obsfm {
namespace {

double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a * b.conjugate()).angle() * 180 / M_PI;
}

double DirectionDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) *
         180 / M_PI;
}

// Rolling ground (+-6 m over 100 m) seen from 100 m by a camera tilted
// 45 deg to the side, which moves 20 m along the strip: nearly a plane, the
// case where the essential matrix alone picked the wrong twin.
struct ObliquePair {
  Rigid3d cam2_from_cam1;
  std::vector<cv::Point2d> n1, n2;
};

ObliquePair MakeObliquePair(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::normal_distribution<double> noise(0, 0.5 / 800);  // 0.5 px at f 800
  const Eigen::Matrix3d world_from_cam =
      Eigen::Matrix3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())) *
      Eigen::Matrix3d(Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitY()));
  auto cam_from_world = [&](const Eigen::Vector3d& center) {
    Rigid3d t;
    t.rotation = Eigen::Quaterniond(world_from_cam.transpose());
    t.translation = -(world_from_cam.transpose() * center);
    return t;
  };
  const Rigid3d cam1 = cam_from_world({0, 0, 100});
  const Rigid3d cam2 = cam_from_world({20, 0, 100});
  ObliquePair pair;
  pair.cam2_from_cam1.rotation = cam2.rotation * cam1.rotation.conjugate();
  pair.cam2_from_cam1.translation =
      (cam2.translation - pair.cam2_from_cam1.rotation * cam1.translation)
          .normalized();
  while (pair.n1.size() < 6000) {
    const double x = 300 * unit(rng), y = 300 * unit(rng);
    const Eigen::Vector3d p(x, y,
                            6 * std::sin(x / 37) * std::cos(y / 23) + 0.02 * x);
    const Eigen::Vector3d a = cam1 * p, b = cam2 * p;
    if (a.z() < 1 || b.z() < 1) continue;
    const Eigen::Vector2d u = a.hnormalized(), v = b.hnormalized();
    // Inside a 1000 x 750 image at f 800.
    if (std::abs(u.x()) > 0.625 || std::abs(u.y()) > 0.47 ||
        std::abs(v.x()) > 0.625 || std::abs(v.y()) > 0.47) {
      continue;
    }
    pair.n1.emplace_back(u.x() + noise(rng), u.y() + noise(rng));
    pair.n2.emplace_back(v.x() + noise(rng), v.y() + noise(rng));
  }
  return pair;
}

// Error of a hypothesis: rotation plus baseline direction, degrees.
double PoseErrorDeg(const Rigid3d& h, const Rigid3d& truth) {
  return AngleDeg(h.rotation, truth.rotation) +
         DirectionDeg(h.translation, truth.translation);
}

// Every hypothesis is refined by a bundle adjustment afterwards, so one of
// them must start in the true pose's basin (a few degrees: the baseline
// direction of a nearly planar pair is weakly fixed), whatever the
// essential matrix picked; and on these pairs it does pick the wrong twin
// at least once (seed 3: 12 deg and 94 deg off with Debian 12's OpenCV).
TEST(RelativePoseHypotheses, IncludeTheTruePoseOfANearlyPlanarObliquePair) {
  int essential_wrong = 0;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const ObliquePair pair = MakeObliquePair(seed);
    const std::vector<Rigid3d> hypotheses =
        RelativePoseHypotheses(pair.n1, pair.n2, 4.0 / 800);
    ASSERT_GE(hypotheses.size(), 2u) << "seed " << seed;
    double best = 1e9;
    for (const Rigid3d& h : hypotheses) {
      EXPECT_NEAR(h.translation.norm(), 1.0, 1e-9);
      best = std::min(best, PoseErrorDeg(h, pair.cam2_from_cam1));
    }
    EXPECT_LT(best, 5.0) << "seed " << seed;
    essential_wrong +=
        PoseErrorDeg(hypotheses.front(), pair.cam2_from_cam1) > 20;
  }
  EXPECT_GE(essential_wrong, 1);
}

TEST(RelativePoseHypotheses, NoneFromTooFewPoints) {
  std::vector<cv::Point2d> n(4, cv::Point2d(0.1, 0.2));
  EXPECT_TRUE(RelativePoseHypotheses(n, n, 0.005).empty());
}

}  // namespace
}  // namespace obsfm
