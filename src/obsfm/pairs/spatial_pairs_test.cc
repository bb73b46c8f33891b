#include "obsfm/pairs/spatial_pairs.h"

#include <gtest/gtest.h>

namespace obsfm {
namespace {

TEST(SpatialPairs, KnnTakesTheNearestWithinTheDistance) {
  // Cameras on a line 10 m apart; height ignored like COLMAP's ignore_z.
  std::vector<Eigen::Vector3d> positions;
  for (int i = 0; i < 6; ++i)
    positions.emplace_back(10.0 * i, 0, i % 2 ? 500 : 0);
  KnnPairOptions options;
  options.max_num_neighbors = 2;
  options.max_distance = 15;
  // Each image pairs with neighbours within 15 m: only adjacent ones.
  EXPECT_EQ(KnnPairs(positions, options),
            (std::vector<ImagePair>{{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}}));
  options.max_distance = 100;
  const auto two = KnnPairs(positions, options);
  // 0 takes 1 and 2; 5 takes 4 and 3; inner ones their two adjacent.
  EXPECT_EQ(two, (std::vector<ImagePair>{
                     {0, 1}, {0, 2}, {1, 2}, {2, 3}, {3, 4}, {3, 5}, {4, 5}}));
  options.ignore_z = false;
  EXPECT_NE(KnnPairs(positions, options), two);
}

TEST(SpatialPairs, Exhaustive) {
  EXPECT_EQ(ExhaustivePairs(4).size(), 6u);
  EXPECT_TRUE(ExhaustivePairs(1).empty());
  EXPECT_EQ(ExhaustivePairs(3),
            (std::vector<ImagePair>{{0, 1}, {0, 2}, {1, 2}}));
}

}  // namespace
}  // namespace obsfm
