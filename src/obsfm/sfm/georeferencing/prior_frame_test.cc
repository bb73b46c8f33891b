#include "obsfm/sfm/georeferencing/prior_frame.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace obsfm {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Nadir cameras 100 m up, yawed by their index, at `centers` (truth frame,
// metres); registered in a model frame that is the truth scaled by 0.1,
// turned 40 deg about a tilted axis and shifted. Priors: the true centres
// and rotations with Gaussian noise (sigma_m on each axis, sigma_deg about
// a random axis).
struct Block {
  Reconstruction rec;
  Sim3d model_from_truth;
  std::map<int64_t, Rigid3d> true_cam_from_world;
};

Rigid3d TruePose(const Eigen::Vector3d& center, int i) {
  Rigid3d pose;
  pose.rotation = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                  Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitZ());
  pose.translation = -(pose.rotation * center);
  return pose;
}

// cam_from_model of a camera whose pose in the truth is `truth`.
Rigid3d InModel(const Sim3d& model_from_truth, const Rigid3d& truth) {
  Rigid3d pose;
  pose.rotation = truth.rotation * model_from_truth.rotation.conjugate();
  const Eigen::Vector3d center =
      model_from_truth * (-(truth.rotation.conjugate() * truth.translation));
  pose.translation = -(pose.rotation * center);
  return pose;
}

Block MakeBlock(const std::vector<Eigen::Vector3d>& centers, double sigma_m,
                double sigma_deg, bool attitude) {
  Block b;
  b.model_from_truth.scale = 0.1;
  b.model_from_truth.rotation =
      Eigen::AngleAxisd(40 * kDeg, Eigen::Vector3d(1, 2, 3).normalized());
  b.model_from_truth.translation = Eigen::Vector3d(3, -7, 2);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 1);
  for (size_t i = 0; i < centers.size(); ++i) {
    const int64_t id = static_cast<int64_t>(i) + 1;
    const Rigid3d truth = TruePose(centers[i], static_cast<int>(i));
    b.true_cam_from_world[id] = truth;
    SfmImage& image = b.rec.images[id];
    image.image_id = id;
    image.registered = true;
    image.cam_from_world = InModel(b.model_from_truth, truth);
    const Eigen::Vector3d n(noise(rng), noise(rng), noise(rng));
    image.prior_center = centers[i] + sigma_m * n;
    image.prior_sigma = Eigen::Vector3d::Constant(sigma_m);
    if (attitude) {
      const Eigen::Vector3d axis =
          Eigen::Vector3d(noise(rng), noise(rng), noise(rng)).normalized();
      image.prior_rotation =
          Eigen::Quaterniond(Eigen::AngleAxisd(sigma_deg * kDeg, axis)) *
          truth.rotation;
    }
  }
  return b;
}

std::vector<Eigen::Vector3d> Grid(int rows, int cols) {
  std::vector<Eigen::Vector3d> centers;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      centers.emplace_back(40.0 * c, 60.0 * r, 100);
  return centers;
}

// The inverse of model_from_truth, against which the tie is compared.
Sim3d TruthFromModel(const Sim3d& m) {
  Sim3d inv;
  inv.scale = 1 / m.scale;
  inv.rotation = m.rotation.conjugate();
  inv.translation = -(inv.scale * (inv.rotation * m.translation));
  return inv;
}

TEST(PriorFrame, TiesAGridBlockAndLeavesOutAWrongPrior) {
  Block b = MakeBlock(Grid(3, 4), 1.0, 1.0, true);
  *b.rec.images.at(6).prior_center += Eigen::Vector3d(80, 0, 0);
  const PriorFrame frame = TiePriorFrame({}, b.rec);
  ASSERT_TRUE(frame.ok) << frame.failure;
  EXPECT_TRUE(frame.from_attitude);
  EXPECT_EQ(frame.images, 12u);
  EXPECT_EQ(frame.inliers, 11u);
  const Sim3d truth = TruthFromModel(b.model_from_truth);
  // 11 centres of 1 m noise spread 66 m (RMS) about their centroid: the
  // scale to about 0.6 % (bound: 4 times that), the shift to a metre or so;
  // the rotation, a mean of 1-deg errors, within 1 deg.
  EXPECT_NEAR(frame.priors_from_model.scale, truth.scale, 0.025 * truth.scale);
  EXPECT_LT(frame.priors_from_model.rotation.angularDistance(truth.rotation),
            1.0 * kDeg);
  EXPECT_GT(frame.center_rmse_m, 0.5);
  EXPECT_LT(frame.center_rmse_m, 2.5);
  EXPECT_NEAR(frame.rotation_rms_deg, 1.0, 0.2);
}

TEST(PriorFrame, CentresOnALineNeedTheAttitudePriors) {
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 6; ++i) line.emplace_back(30.0 * i, 0, 100);
  const Block with = MakeBlock(line, 1.0, 1.0, true);
  const PriorFrame tied = TiePriorFrame({}, with.rec);
  ASSERT_TRUE(tied.ok) << tied.failure;
  EXPECT_LT(tied.priors_from_model.rotation.angularDistance(
                TruthFromModel(with.model_from_truth).rotation),
            1.0 * kDeg);
  const Block without = MakeBlock(line, 1.0, 1.0, false);
  const PriorFrame untied = TiePriorFrame({}, without.rec);
  EXPECT_FALSE(untied.ok);
  EXPECT_NE(untied.failure.find("line"), std::string::npos) << untied.failure;
}

TEST(PriorFrame, WithoutAttitudeTheCentresOfAGridFixTheFrame) {
  const Block b = MakeBlock(Grid(3, 4), 1.0, 0, false);
  const PriorFrame frame = TiePriorFrame({}, b.rec);
  ASSERT_TRUE(frame.ok) << frame.failure;
  EXPECT_FALSE(frame.from_attitude);
  const Sim3d truth = TruthFromModel(b.model_from_truth);
  EXPECT_NEAR(frame.priors_from_model.scale, truth.scale, 0.025 * truth.scale);
  EXPECT_LT(frame.priors_from_model.rotation.angularDistance(truth.rotation),
            1.0 * kDeg);
}

TEST(PriorFrame, TooFewOrTooCloseImagesTieNothing) {
  Block two = MakeBlock(Grid(1, 2), 1.0, 1.0, true);
  const PriorFrame few = TiePriorFrame({}, two.rec);
  EXPECT_FALSE(few.ok);
  EXPECT_EQ(few.failure, "2 registered images with a GNSS prior (< 3)");
  // One GNSS position written into every image: no scale.
  Block stuck = MakeBlock(Grid(2, 3), 1.0, 1.0, true);
  for (auto& [id, image] : stuck.rec.images)
    image.prior_center = Eigen::Vector3d(5, 5, 100);
  const PriorFrame still = TiePriorFrame({}, stuck.rec);
  EXPECT_FALSE(still.ok);
}

// A new image's pose checked through the tie: at its true pose it agrees
// within the noise; 40 m off or turned 15 deg it does not; and the pose the
// priors give is the true one when the priors are exact.
TEST(PriorFrame, AgreementOfAPoseWithItsPriors) {
  const Block b = MakeBlock(Grid(3, 4), 1.0, 1.0, true);
  const PriorFrame frame = TiePriorFrame({}, b.rec);
  ASSERT_TRUE(frame.ok);
  const Eigen::Vector3d center(60, 30, 100);
  const Rigid3d truth = TruePose(center, 20);
  SfmImage image;
  image.prior_center = center;
  image.prior_sigma = Eigen::Vector3d::Constant(1.0);
  image.prior_rotation = truth.rotation;
  const Rigid3d at_truth = InModel(b.model_from_truth, truth);
  const PriorAgreement good = AgreementWithPriors(frame, image, at_truth);
  EXPECT_LT(good.center_error_m, 3.0);
  EXPECT_LT(good.center_sigmas, 3.0);
  EXPECT_LT(good.rotation_error_deg, 1.0);

  Rigid3d moved = truth;
  moved.translation -= moved.rotation * Eigen::Vector3d(40, 0, 0);
  const PriorAgreement far =
      AgreementWithPriors(frame, image, InModel(b.model_from_truth, moved));
  EXPECT_NEAR(far.center_error_m, 40.0, 3.0);
  EXPECT_GT(far.center_sigmas, 10.0);

  Rigid3d turned = truth;
  turned.rotation =
      Eigen::AngleAxisd(15 * kDeg, Eigen::Vector3d::UnitY()) * truth.rotation;
  turned.translation = -(turned.rotation * center);
  const PriorAgreement off =
      AgreementWithPriors(frame, image, InModel(b.model_from_truth, turned));
  EXPECT_NEAR(off.rotation_error_deg, 15.0, 1.0);

  const Rigid3d predicted = PoseFromPriors(frame, image);
  EXPECT_LT(predicted.rotation.angularDistance(at_truth.rotation), 1.0 * kDeg);
  const Eigen::Vector3d c_pred =
      -(predicted.rotation.conjugate() * predicted.translation);
  const Eigen::Vector3d c_true =
      -(at_truth.rotation.conjugate() * at_truth.translation);
  // Model units are 10 m: within 3 m.
  EXPECT_LT((c_pred - c_true).norm(), 0.3);
}

}  // namespace
}  // namespace obsfm
