#include "obsfm/sfm/model_comparison.h"

#include <gtest/gtest.h>

#include <cmath>

namespace obsfm {
namespace {

// `n` cameras with centres from `center(i)`, each turned its own way.
std::map<std::string, PoseSample> Cameras(int n,
                                          Eigen::Vector3d (*center)(int)) {
  std::map<std::string, PoseSample> poses;
  for (int i = 0; i < n; ++i) {
    PoseSample p;
    p.cam_from_world = Eigen::AngleAxisd(
        0.3 * i,
        Eigen::Vector3d(std::sin(i), 1, std::cos(2.0 * i)).normalized());
    p.center = center(i);
    poses[std::to_string(i)] = p;
  }
  return poses;
}

// The estimate: the reference in a frame of its own (twice the scale,
// turned 2 rad about a skew axis, shifted).
std::map<std::string, PoseSample> InOtherFrame(
    const std::map<std::string, PoseSample>& reference) {
  Sim3d sim;
  sim.scale = 2;
  sim.rotation = Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, -1, 2).normalized());
  sim.translation = Eigen::Vector3d(7, 8, -9);
  std::map<std::string, PoseSample> out;
  for (const auto& [name, p] : reference) {
    out[name] = {p.cam_from_world * sim.rotation.conjugate(), sim * p.center};
  }
  return out;
}

TEST(ComparePoses, TheSameBlockInAnotherFrameHasNoError) {
  const auto reference = Cameras(12, [](int i) {
    return Eigen::Vector3d(10.0 * (i % 4), 7.0 * (i / 4), 1);
  });
  const PoseComparison c = ComparePoses(reference, InOtherFrame(reference));
  EXPECT_EQ(c.common_images, 12u);
  EXPECT_NEAR(c.position_rmse, 0, 1e-9);
  EXPECT_NEAR(c.rotation_rmse_deg, 0, 1e-6);
  EXPECT_NEAR(c.reference_from_estimate.scale, 0.5, 1e-12);
}

// Centres on a line (one strip) leave the similarity's turn about it to
// the rotations: without them it came out arbitrary (178 deg on a
// synthetic strip).
TEST(ComparePoses, CentresOnALineTakeTheTurnAboutItFromTheRotations) {
  const auto reference =
      Cameras(12, [](int i) { return Eigen::Vector3d(3.0 * i, 2.0 * i, 100); });
  const PoseComparison c = ComparePoses(reference, InOtherFrame(reference));
  EXPECT_NEAR(c.position_rmse, 0, 1e-9);
  EXPECT_NEAR(c.rotation_rmse_deg, 0, 1e-6);
}

// Without alignment the poses are compared as they are.
TEST(ComparePoses, WithoutAlignmentThePosesAreComparedAsTheyAre) {
  const auto reference = Cameras(
      5, [](int i) { return Eigen::Vector3d(10.0 * i, 3.0 * i * i, 0); });
  auto estimate = reference;
  estimate["0"].center += Eigen::Vector3d(0, 0, 5);
  const PoseComparison c = ComparePoses(reference, estimate, false);
  EXPECT_NEAR(c.position_rmse, std::sqrt(25.0 / 5), 1e-12);
  EXPECT_NEAR(c.position_max, 5, 1e-12);
  EXPECT_NEAR(c.rotation_rmse_deg, 0, 1e-9);
}

}  // namespace
}  // namespace obsfm
