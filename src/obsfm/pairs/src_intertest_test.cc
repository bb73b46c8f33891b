#include "obsfm/pairs/src_intertest.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>

namespace obsfm {
namespace {

FootprintInput Rect(double x, double y, double w, double h,
                    double height = 100) {
  FootprintInput in;
  in.polygon = ConvexHull({{x, y}, {x + w, y}, {x + w, y + h}, {x, y + h}});
  in.center = Eigen::Vector2d(x + w / 2, y + h / 2);
  in.camera_center = Eigen::Vector3d(in.center.x(), in.center.y(), height);
  in.image_right = Eigen::Vector2d(1, 0);
  in.valid = true;
  return in;
}

std::set<std::pair<uint32_t, uint32_t>> PairSet(const SrcInterTestResult& r) {
  std::set<std::pair<uint32_t, uint32_t>> out;
  for (const auto& p : r.pairs) {
    EXPECT_LT(p.i, p.j);
    EXPECT_TRUE(out.emplace(p.i, p.j).second)
        << "pair twice: " << p.i << " " << p.j;
  }
  return out;
}

TEST(SrcInterTest, ThreeSquaresInARowEachPairTestedOnce) {
  // [0,1], [0.5,1.5], [1,2]: 0-1 and 1-2 overlap by half, 0-2 only touch.
  const std::vector<FootprintInput> images = {
      Rect(0, 0, 1, 1), Rect(0.5, 0, 1, 1), Rect(1, 0, 1, 1)};
  SrcInterTestOptions options;
  options.num_threads = 1;
  const SrcInterTestResult r = SrcInterTest(images, options);
  EXPECT_EQ(PairSet(r),
            (std::set<std::pair<uint32_t, uint32_t>>{{0, 1}, {1, 2}}));
  for (const auto& p : r.pairs) EXPECT_NEAR(p.area, 0.5, 1e-6);
  // Three pairs, each tested once although each image searches both others.
  EXPECT_EQ(r.intersection_tests, 3u);
  options.use_sdc = false;
  EXPECT_EQ(SrcInterTest(images, options).intersection_tests, 3u);
}

TEST(SrcInterTest, SocNeedsHalfTheTargetWidthAndHeight) {
  SrcInterTestOptions options;
  options.num_threads = 1;
  // Overlap 0.4 wide: fails R_o = 0.5; 0.6 wide passes.
  auto soc = [&](double shift) {
    const auto r =
        SrcInterTest({Rect(0, 0, 1, 1), Rect(shift, 0, 1, 1)}, options);
    EXPECT_EQ(r.pairs.size(), 1u);
    return r.pairs.empty() ? false : static_cast<bool>(r.pairs[0].soc);
  };
  EXPECT_FALSE(soc(0.6));
  EXPECT_TRUE(soc(0.4));
  // Either image may be the target: a small footprint inside a big one
  // passes for the small one.
  const auto nested =
      SrcInterTest({Rect(0, 0, 10, 10), Rect(4, 4, 1, 1)}, options);
  ASSERT_EQ(nested.pairs.size(), 1u);
  EXPECT_TRUE(nested.pairs[0].soc);
  options.overlap_ratio = 0.0;
  EXPECT_TRUE(SrcInterTest({Rect(0, 0, 1, 1), Rect(0.99, 0, 1, 1)}, options)
                  .pairs[0]
                  .soc);
}

TEST(SrcInterTest, SocEnvelopesInTheImageFrame) {
  // Two 2 x 1 rectangles along a 45-degree strip, shifted by 0.8 along it:
  // in the image frame the overlap is 1.2 of 2 long and 1 of 1 wide (passes);
  // east/north envelopes would say otherwise.
  const double c = std::sqrt(0.5);
  auto rotated = [&](double shift) {
    const Eigen::Vector2d u(c, c), v(-c, c);
    const Eigen::Vector2d o = u * shift;
    FootprintInput in;
    in.polygon = ConvexHull({o, o + 2 * u, o + 2 * u + v, o + v});
    in.center = o + u + 0.5 * v;
    in.camera_center = Eigen::Vector3d(in.center.x(), in.center.y(), 50);
    in.image_right = u;
    in.valid = true;
    return in;
  };
  SrcInterTestOptions options;
  options.num_threads = 1;
  const auto r = SrcInterTest({rotated(0), rotated(0.8)}, options);
  ASSERT_EQ(r.pairs.size(), 1u);
  EXPECT_TRUE(r.pairs[0].soc);
  const auto far = SrcInterTest({rotated(0), rotated(1.2)}, options);
  ASSERT_EQ(far.pairs.size(), 1u);
  EXPECT_FALSE(far.pairs[0].soc);  // 0.8 of 2 < 0.5 * 2
}

TEST(SrcInterTest, IntersectionAngleBetweenTheViewingRays) {
  // Both footprints centred at x = 0 +- 0.25, cameras 100 m up and 100 m to
  // either side: rays 45 deg off nadir, opposite, so 90 deg apart.
  FootprintInput a = Rect(-1, -1, 2, 2), b = Rect(-1, -1, 2, 2);
  a.camera_center = Eigen::Vector3d(-100, 0, 100);
  b.camera_center = Eigen::Vector3d(100, 0, 100);
  const CandidatePair p = EvaluatePair({a, b}, 0, 1, 0.5);
  EXPECT_NEAR(p.angle_deg, 90.0, 1e-4);
  EXPECT_NEAR(p.area, 4.0, 1e-6);
  FootprintInput c = Rect(-1, -1, 2, 2);
  EXPECT_NEAR(EvaluatePair({c, c}, 0, 1, 0.5).angle_deg, 0.0, 1e-3);
}

TEST(SrcInterTest, DegenerateBlocks) {
  SrcInterTestOptions options;
  EXPECT_TRUE(SrcInterTest({}, options).pairs.empty());
  EXPECT_TRUE(SrcInterTest({Rect(0, 0, 1, 1)}, options).pairs.empty());
  // Fifty identical footprints: every pair, no hang.
  std::vector<FootprintInput> same(50, Rect(3, 3, 2, 1));
  const auto r = SrcInterTest(same, options);
  EXPECT_EQ(PairSet(r).size(), 50u * 49 / 2);
  // An invalid footprint intersects nothing and costs no test.
  std::vector<FootprintInput> with_invalid = {Rect(0, 0, 1, 1),
                                              Rect(0.5, 0, 1, 1)};
  with_invalid[1].valid = false;
  const auto none = SrcInterTest(with_invalid, options);
  EXPECT_TRUE(none.pairs.empty());
  EXPECT_EQ(none.intersection_tests, 0u);
}

TEST(SrcInterTest, MaxNeighborsCapsTheSearch) {
  std::vector<FootprintInput> same(30, Rect(0, 0, 1, 1));
  SrcInterTestOptions options;
  options.max_neighbors = 5;
  options.num_threads = 1;
  const auto r = SrcInterTest(same, options);
  EXPECT_EQ(r.images_capped, 30);
  EXPECT_LT(r.pairs.size(), 30u * 29 / 2);
}

// SDC against the exhaustive test on random irregular blocks: random
// positions, headings and footprint sizes.
TEST(SrcInterTest, SdcFindsWhatTheExhaustiveTestFinds) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(0, 1000), size(40, 160),
      angle(0, M_PI);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<FootprintInput> images;
    for (int k = 0; k < 400; ++k) {
      const Eigen::Vector2d c(pos(rng), pos(rng));
      const double w = size(rng), h = size(rng) * 0.7, a = angle(rng);
      const Eigen::Vector2d u(std::cos(a), std::sin(a)), v(-u.y(), u.x());
      FootprintInput in;
      in.polygon =
          ConvexHull({c - u * w / 2 - v * h / 2, c + u * w / 2 - v * h / 2,
                      c + u * w / 2 + v * h / 2, c - u * w / 2 + v * h / 2});
      in.center = c;
      in.camera_center = Eigen::Vector3d(c.x(), c.y(), 120);
      in.image_right = u;
      in.valid = true;
      images.push_back(in);
    }
    SrcInterTestOptions options;
    const auto sdc = PairSet(SrcInterTest(images, options));
    options.use_sdc = false;
    const auto all = PairSet(SrcInterTest(images, options));
    size_t found = 0;
    for (const auto& p : sdc) {
      EXPECT_TRUE(all.count(p)) << "SDC pair that does not intersect";
    }
    for (const auto& p : all) found += sdc.count(p);
    const double recall = static_cast<double>(found) / all.size();
    std::printf("random block %d: %zu pairs, SDC recall %.4f\n", trial,
                all.size(), recall);
    EXPECT_GE(recall, 0.97) << "trial " << trial;
  }
}

}  // namespace
}  // namespace obsfm
