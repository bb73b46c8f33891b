#include "obsfm/sfm/global/rotation_averaging.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

namespace obsfm {
namespace {

Eigen::Quaterniond RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  return Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized();
}

Eigen::Quaterniond SmallRotation(std::mt19937& rng, double sigma_deg) {
  std::normal_distribution<double> g(0, sigma_deg * M_PI / 180);
  const Eigen::Vector3d v(g(rng), g(rng), g(rng));
  if (v.norm() == 0) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(v.norm(), v.normalized()));
}

struct RandomGraph {
  std::map<int64_t, Eigen::Quaterniond> truth, priors;
  std::vector<RelativeRotation> relative;
  std::set<size_t> outliers;  // indices into relative
};

// 80 images with random rotations at random places in a unit square, each
// joined to its 6 nearest (a view graph's local structure) and one random
// other; 0.05 deg noise on the relative rotations, 12 % of them replaced by
// random rotations; attitude priors with 3 deg noise.
RandomGraph MakeGraph(unsigned seed) {
  std::mt19937 rng(seed);
  RandomGraph g;
  const int n = 80;
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::Vector2d> place(n + 1);
  for (int i = 1; i <= n; ++i) {
    g.truth[i] = RandomRotation(rng);
    g.priors[i] = SmallRotation(rng, 3.0) * g.truth[i];
    place[i] = Eigen::Vector2d(u(rng), u(rng));
  }
  std::uniform_int_distribution<int> pick(1, n);
  std::set<std::pair<int, int>> seen;
  for (int i = 1; i <= n; ++i) {
    std::vector<std::pair<double, int>> by_distance;
    for (int j = 1; j <= n; ++j) {
      if (j != i) by_distance.push_back({(place[j] - place[i]).norm(), j});
    }
    std::sort(by_distance.begin(), by_distance.end());
    std::vector<int> partners = {pick(rng)};
    for (int k = 0; k < 6; ++k) partners.push_back(by_distance[k].second);
    for (int j : partners) {
      const int a = std::min(i, j), b = std::max(i, j);
      if (a == b || !seen.insert({a, b}).second) continue;
      RelativeRotation r;
      r.image_id1 = a;
      r.image_id2 = b;
      r.weight = 50 + 400 * u(rng);
      r.cam2_from_cam1 =
          SmallRotation(rng, 0.05) * g.truth[b] * g.truth[a].conjugate();
      if (u(rng) < 0.12) {
        r.cam2_from_cam1 = RandomRotation(rng);
        g.outliers.insert(g.relative.size());
      }
      g.relative.push_back(r);
    }
  }
  return g;
}

// The rotation taking the estimate's frame to the truth's (the mean of
// truth^-1 * estimate) and the RMS angle left after it.
double AlignedRmsDeg(const std::map<int64_t, Eigen::Quaterniond>& estimate,
                     const std::map<int64_t, Eigen::Quaterniond>& truth,
                     double* frame_offset_deg) {
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  const Eigen::Quaterniond first =
      truth.at(estimate.begin()->first).conjugate() * estimate.begin()->second;
  for (const auto& [id, q] : estimate) {
    Eigen::Quaterniond d = truth.at(id).conjugate() * q;
    if (d.coeffs().dot(first.coeffs()) < 0) d.coeffs() *= -1;
    sum += d.coeffs();
  }
  const Eigen::Quaterniond offset = Eigen::Quaterniond(sum).normalized();
  *frame_offset_deg = RotationAngleDeg(offset);
  double s2 = 0;
  for (const auto& [id, q] : estimate) {
    s2 +=
        std::pow(RotationAngleDeg((truth.at(id) * offset).conjugate() * q), 2);
  }
  return std::sqrt(s2 / estimate.size());
}

void CheckOutliersDropped(const RandomGraph& g,
                          const RotationAveragingResult& result) {
  std::set<size_t> dropped;
  for (const auto& [e, residual] : result.dropped) dropped.insert(e);
  EXPECT_EQ(dropped, g.outliers);
  EXPECT_EQ(result.rotations.size(), g.truth.size());
}

TEST(RotationAveraging, PriorSeededRandomGraphWithOutliers) {
  const RandomGraph g = MakeGraph(3);
  ASSERT_GT(g.outliers.size(), 10u);
  const RotationAveragingResult result =
      AverageRotations(g.relative, g.priors, RotationAveragingOptions{});
  EXPECT_TRUE(result.used_priors);
  EXPECT_TRUE(result.rejected_priors.empty());  // 3 deg noise is not wrong
  CheckOutliersDropped(g, result);
  double offset = 0;
  const double rms = AlignedRmsDeg(result.rotations, g.truth, &offset);
  std::printf("with priors: %.4f deg RMS, frame %.3f deg off, %d rounds\n", rms,
              offset, result.rounds);
  // Edge noise 0.05 deg, each image in about 10 edges.
  EXPECT_LT(rms, 0.05);
  // The frame is the priors' mean: 3 deg / sqrt(80) an axis, 3 x bound.
  EXPECT_LT(offset, 3 * 3.0 * std::sqrt(3.0 / 80));
}

// The Brighton block's failure: a strip's gimbal yaw 180 deg off the
// images' (a turn about the optical axis of a nadir camera), and one image
// 40 deg off. Those priors are not used, and the rotations come out as
// accurate as with good priors.
TEST(RotationAveraging, PriorsAtOddsWithTheRelativeRotationsAreNotUsed) {
  RandomGraph g = MakeGraph(3);
  const Eigen::Quaterniond flip(
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));
  std::set<int64_t> wrong;
  for (int64_t id = 1; id <= 16; ++id) {
    g.priors[id] = flip * g.priors[id];
    wrong.insert(id);
  }
  g.priors[50] = Eigen::Quaterniond(Eigen::AngleAxisd(
                     40 * M_PI / 180, Eigen::Vector3d(1, 2, 0).normalized())) *
                 g.priors[50];
  wrong.insert(50);
  const RotationAveragingResult result =
      AverageRotations(g.relative, g.priors, RotationAveragingOptions{});
  std::set<int64_t> rejected;
  for (const auto& [id, deg] : result.rejected_priors) {
    rejected.insert(id);
    EXPECT_GT(deg, 30) << id;
  }
  EXPECT_EQ(rejected, wrong);
  CheckOutliersDropped(g, result);
  double offset = 0;
  const double rms = AlignedRmsDeg(result.rotations, g.truth, &offset);
  std::printf("17 wrong priors: %.4f deg RMS, frame %.3f deg off\n", rms,
              offset);
  EXPECT_LT(rms, 0.05);
  EXPECT_LT(offset, 3 * 3.0 * std::sqrt(3.0 / 63));

  // Used anyway (the check off), they turn their images away.
  RotationAveragingOptions unchecked;
  unchecked.max_prior_error_deg = 0;
  const RotationAveragingResult blind =
      AverageRotations(g.relative, g.priors, unchecked);
  EXPECT_TRUE(blind.rejected_priors.empty());
  EXPECT_GT(blind.dropped.size(), g.outliers.size());
}

// The 5000-image block's failure: a chain of six images (a triangle, then
// a path) joined to the rest by one relative rotation `bridge_error_deg`
// off. Returns the index of that relative rotation.
size_t AddChainOnABridge(RandomGraph* g, double bridge_error_deg,
                         unsigned seed) {
  std::mt19937 rng(seed);
  const std::vector<std::pair<int64_t, int64_t>> chain = {
      {101, 102}, {101, 103}, {102, 103}, {103, 104}, {104, 105}, {105, 106}};
  for (int64_t id = 101; id <= 106; ++id) {
    g->truth[id] = RandomRotation(rng);
    g->priors[id] = SmallRotation(rng, 3.0) * g->truth[id];
  }
  auto add = [&](int64_t a, int64_t b, const Eigen::Quaterniond& error) {
    RelativeRotation r;
    r.image_id1 = a;
    r.image_id2 = b;
    r.weight = 300;
    r.cam2_from_cam1 = error * g->truth[b] * g->truth[a].conjugate();
    g->relative.push_back(r);
  };
  for (const auto& [a, b] : chain) add(a, b, SmallRotation(rng, 0.05));
  add(106, 1,
      Eigen::Quaterniond(
          Eigen::AngleAxisd(bridge_error_deg * M_PI / 180,
                            Eigen::Vector3d(1, -2, 1).normalized())));
  return g->relative.size() - 1;
}

// The chain's worst rotation relative to image 1's (the frame is the
// priors' mean, itself off the truth's).
double WorstChainErrorDeg(const RotationAveragingResult& result,
                          const RandomGraph& g) {
  const Eigen::Quaterniond q1 = result.rotations.at(1), t1 = g.truth.at(1);
  double worst = 0;
  for (int64_t id = 101; id <= 106; ++id) {
    const Eigen::Quaterniond estimate =
        result.rotations.at(id) * q1.conjugate();
    const Eigen::Quaterniond truth = g.truth.at(id) * t1.conjugate();
    worst = std::max(worst, RotationAngleDeg(estimate * truth.conjugate()));
  }
  return worst;
}

// Its priors (3 deg noise each, six of them) show the bridge's 6 deg: it is
// dropped, and the chain placed by its priors; a right bridge is kept.
TEST(RotationAveraging, ABridgeAtOddsWithThePriorsBeyondItIsDropped) {
  RandomGraph g = MakeGraph(3);
  const size_t bridge = AddChainOnABridge(&g, 6.0, 21);
  const RotationAveragingResult result =
      AverageRotations(g.relative, g.priors, RotationAveragingOptions{});
  EXPECT_EQ(result.dropped_bridges, std::set<size_t>{bridge});
  const double worst = WorstChainErrorDeg(result, g);
  std::printf("chain on a 6 deg bridge: worst %.2f deg\n", worst);
  // The mean of six priors: 3 deg / sqrt(6) an axis.
  EXPECT_LT(worst, 3.0);

  RotationAveragingOptions unchecked;
  unchecked.max_bridge_sigmas = 0;
  const RotationAveragingResult blind =
      AverageRotations(g.relative, g.priors, unchecked);
  EXPECT_TRUE(blind.dropped_bridges.empty());
  EXPECT_GT(WorstChainErrorDeg(blind, g), 5.0);

  RandomGraph right = MakeGraph(3);
  AddChainOnABridge(&right, 0.05, 21);
  const RotationAveragingResult kept = AverageRotations(
      right.relative, right.priors, RotationAveragingOptions{});
  EXPECT_TRUE(kept.dropped_bridges.empty());
  EXPECT_LT(WorstChainErrorDeg(kept, right), 0.2);
}

// A strip of 200 images, each joined to the next two (a sparse view graph
// like a UAV strip's), whose relative rotations are 0.5 deg noisy each
// axis though 5000 inliers each say 0.014 deg; 3 deg attitude priors.
RandomGraph MakeNoisyStrip(unsigned seed) {
  std::mt19937 rng(seed);
  RandomGraph g;
  const int n = 200;
  for (int i = 1; i <= n; ++i) {
    g.truth[i] = RandomRotation(rng);
    g.priors[i] = SmallRotation(rng, 3.0) * g.truth[i];
  }
  for (int i = 1; i <= n; ++i) {
    for (int j = i + 1; j <= std::min(n, i + 2); ++j) {
      RelativeRotation r;
      r.image_id1 = i;
      r.image_id2 = j;
      r.weight = 5000;
      r.cam2_from_cam1 =
          SmallRotation(rng, 0.5) * g.truth[j] * g.truth[i].conjugate();
      g.relative.push_back(r);
    }
  }
  return g;
}

// The noise the strip's own residuals show is used: the priors then hold
// the drift of the chain, which relative rotations weighted by their
// inlier counts alone let run.
TEST(RotationAveraging, TheBlocksOwnRelativeNoiseWeighsThePriors) {
  const RandomGraph g = MakeNoisyStrip(13);
  const RotationAveragingResult result =
      AverageRotations(g.relative, g.priors, RotationAveragingOptions{});
  RotationAveragingOptions assumed;
  assumed.estimate_relative_sigma = false;
  const RotationAveragingResult fixed =
      AverageRotations(g.relative, g.priors, assumed);
  // 0.5 deg at 5000 inliers is 0.5 sqrt(50) = 3.54 deg at 100.
  const double truth_sigma = 0.5 * std::sqrt(5000 / 100.0);
  EXPECT_NEAR(result.estimated_relative_sigma_deg, truth_sigma,
              0.2 * truth_sigma);
  EXPECT_EQ(result.relative_sigma_deg, result.estimated_relative_sigma_deg);
  EXPECT_EQ(fixed.relative_sigma_deg, assumed.relative_sigma_deg);
  EXPECT_TRUE(result.dropped.empty());
  double offset = 0;
  const double rms = AlignedRmsDeg(result.rotations, g.truth, &offset),
               fixed_rms = AlignedRmsDeg(fixed.rotations, g.truth, &offset);
  std::printf(
      "noisy strip: sigma %.2f deg at 100 inliers; %.3f deg RMS, "
      "%.3f with the inlier-count sigma\n",
      result.estimated_relative_sigma_deg, rms, fixed_rms);
  EXPECT_LT(rms, 0.7 * fixed_rms);

  // Relative rotations as accurate as their weights say: the floor holds.
  const RandomGraph dense = MakeGraph(3);
  const RotationAveragingResult floor = AverageRotations(
      dense.relative, dense.priors, RotationAveragingOptions{});
  EXPECT_GT(floor.estimated_relative_sigma_deg, 0);
  EXPECT_LT(floor.estimated_relative_sigma_deg, assumed.relative_sigma_deg);
  EXPECT_EQ(floor.relative_sigma_deg, assumed.relative_sigma_deg);
}

TEST(RotationAveraging, WithoutPriorsTheSpanningTreeStartsIt) {
  const RandomGraph g = MakeGraph(5);
  const RotationAveragingResult result =
      AverageRotations(g.relative, {}, RotationAveragingOptions{});
  EXPECT_FALSE(result.used_priors);
  CheckOutliersDropped(g, result);
  double offset = 0;
  const double rms = AlignedRmsDeg(result.rotations, g.truth, &offset);
  std::printf("without priors: %.4f deg RMS, %d rounds\n", rms, result.rounds);
  EXPECT_LT(rms, 0.05);
  for (size_t e = 0; e < g.relative.size(); ++e) {
    if (!g.outliers.count(e)) {
      EXPECT_LT(result.residual_deg[e], 0.5) << e;
    }
  }
}

TEST(RotationAveraging, AnImageWhoseEdgesAreAllWrongIsNotPlaced) {
  RandomGraph g = MakeGraph(7);
  std::mt19937 rng(11);
  for (size_t e = 0; e < g.relative.size(); ++e) {
    RelativeRotation& r = g.relative[e];
    if (r.image_id1 == 40 || r.image_id2 == 40) {
      r.cam2_from_cam1 = RandomRotation(rng);
      g.outliers.insert(e);
    }
  }
  const RotationAveragingResult result =
      AverageRotations(g.relative, g.priors, RotationAveragingOptions{});
  EXPECT_FALSE(result.rotations.count(40));
  EXPECT_EQ(result.rotations.size(), g.truth.size() - 1);
}

TEST(RotationAveraging, OptionsAreChecked) {
  RotationAveragingOptions o;
  o.relative_sigma_deg = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = {};
  o.max_rounds = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = {};
  o.max_bridge_sigmas = -1;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = {};
  o.max_bridge_sigmas = 0;  // the check off
  EXPECT_NO_THROW(o.Check());
}

}  // namespace
}  // namespace obsfm
