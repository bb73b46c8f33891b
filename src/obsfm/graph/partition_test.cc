#include "obsfm/graph/partition.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

namespace obsfm {
namespace {

using Pairs = std::vector<std::pair<int64_t, int64_t>>;

// Every pair in exactly one part.
void ExpectEachPairOnce(const PairPartition& p, size_t num_pairs) {
  std::vector<int> seen(num_pairs, 0);
  for (const auto& part : p.pairs_of_part) {
    for (const size_t i : part) ++seen.at(i);
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1),
            static_cast<long>(num_pairs));
}

TEST(PartitionPairs, APathIsCutIntoContiguousStretches) {
  // 1-2-3-4-5-6-7, given shuffled: three parts of two pairs, each a
  // stretch of the path, two images at the cuts.
  const Pairs pairs = {{4, 5}, {1, 2}, {6, 7}, {2, 3}, {5, 6}, {3, 4}};
  const PairPartition p = PartitionPairs(pairs, 3);
  ASSERT_EQ(p.pairs_of_part.size(), 3u);
  ExpectEachPairOnce(p, pairs.size());
  for (const auto& part : p.pairs_of_part) {
    ASSERT_EQ(part.size(), 2u);
    // Two consecutive path edges share an image.
    const auto& a = pairs[part[0]];
    const auto& b = pairs[part[1]];
    EXPECT_TRUE(a.first == b.first || a.first == b.second ||
                a.second == b.first || a.second == b.second);
  }
  EXPECT_EQ(p.images_shared, 2u);
}

TEST(PartitionPairs, StripsOfAFlightSplitAcrossTheStrips) {
  // 6 strips of 40 images, neighbours along a strip and across strips:
  // balanced pairs, and the images two parts both need are one cross-
  // section of the block (a few per strip), not a strip.
  Pairs pairs;
  auto id = [](int s, int e) { return int64_t{s} * 100 + e; };
  for (int s = 0; s < 6; ++s) {
    for (int e = 0; e < 40; ++e) {
      if (e + 1 < 40) pairs.push_back({id(s, e), id(s, e + 1)});
      if (s + 1 < 6) pairs.push_back({id(s, e), id(s + 1, e)});
    }
  }
  for (const int parts : {1, 2, 3}) {
    const PairPartition p = PartitionPairs(pairs, parts);
    ExpectEachPairOnce(p, pairs.size());
    for (const auto& part : p.pairs_of_part) {
      EXPECT_NEAR(static_cast<double>(part.size()),
                  static_cast<double>(pairs.size()) / parts, 8.0)
          << parts << " parts";
    }
    EXPECT_LE(p.images_shared, (parts - 1) * 12u) << parts << " parts";
    if (parts == 1) EXPECT_EQ(p.images_shared, 0u);
  }
}

TEST(PartitionPairs, ComponentsAndMorePartsThanPairs) {
  const Pairs pairs = {{1, 2}, {10, 11}};
  const PairPartition p = PartitionPairs(pairs, 4);
  ASSERT_EQ(p.pairs_of_part.size(), 4u);
  ExpectEachPairOnce(p, pairs.size());
  EXPECT_EQ(p.images_shared, 0u);
  EXPECT_THROW(PartitionPairs(pairs, 0), std::invalid_argument);
  EXPECT_TRUE(PartitionPairs({}, 2).pairs_of_part[0].empty());
}

}  // namespace
}  // namespace obsfm
