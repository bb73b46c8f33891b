#include "obsfm/matching/two_nearest.h"

#include <gtest/gtest.h>

#include <random>

namespace obsfm {
namespace {

// The GPU's partials merged in any grouping and order give what Add gives
// over all candidates in index order: dot products from a small range so
// that ties are frequent.
TEST(TwoNearest, MergeOfPartsIsAddOverTheWhole) {
  std::mt19937 rng(2);
  std::uniform_int_distribution<int> dot(0, 6), parts(1, 5);
  for (int trial = 0; trial < 2000; ++trial) {
    const int n = 1 + trial % 12;
    std::vector<float> dots(n);
    for (float& d : dots) d = static_cast<float>(dot(rng));
    TwoNearest whole;
    for (int j = 0; j < n; ++j) whole.Add(dots[j], j);
    // Contiguous parts, merged in a shuffled order.
    std::vector<TwoNearest> pieces;
    for (int start = 0; start < n;) {
      const int end = std::min(n, start + parts(rng));
      TwoNearest piece;
      for (int j = start; j < end; ++j) piece.Add(dots[j], j);
      pieces.push_back(piece);
      start = end;
    }
    std::shuffle(pieces.begin(), pieces.end(), rng);
    TwoNearest merged;
    for (const TwoNearest& p : pieces) merged.Merge(p);
    ASSERT_EQ(merged.first, whole.first) << trial;
    ASSERT_EQ(merged.second, whole.second) << trial;
    ASSERT_EQ(merged.index, whole.index) << trial;
  }
}

TEST(TwoNearest, TiesKeepTheLowerIndex) {
  TwoNearest a, b;
  a.Add(5, 7);
  b.Add(5, 2);
  a.Merge(b);
  EXPECT_EQ(a.index, 2);
  EXPECT_EQ(a.first, 5);
  EXPECT_EQ(a.second, 5);
}

// The cap keeps the first matches in row order.
TEST(TwoNearest, AtMostMaxNumMatches) {
  std::vector<TwoNearest> rows(5), cols(5);
  for (int i = 0; i < 5; ++i) {
    rows[i] = TwoNearest{262144, 0, i};
    cols[i] = TwoNearest{262144, 0, i};
  }
  MatchingOptions o;
  o.max_num_matches = 3;
  EXPECT_EQ(MatchesFromNeighbours(o, rows, cols),
            (FeatureMatches{{0, 0}, {1, 1}, {2, 2}}));
  o.max_num_matches = 32768;
  EXPECT_EQ(MatchesFromNeighbours(o, rows, cols).size(), 5u);
}

// The vectorised scan over row blocks gives Add over every row and column
// in index order: small integer products so that ties are frequent, -1 for
// candidates off the band, widths around the SIMD lane count.
TEST(TwoNearestScan, EqualsAddOverEveryRowAndColumn) {
  std::mt19937 rng(8);
  std::uniform_int_distribution<int> dot(-1, 5), block(1, 7);
  for (int trial = 0; trial < 300; ++trial) {
    const int n1 = 1 + trial % 23, n2 = 1 + (7 * trial) % 53;
    const std::ptrdiff_t stride = n2 + trial % 3;
    std::vector<float> dots(n1 * stride, 99);  // padding never read
    for (int i = 0; i < n1; ++i) {
      for (int j = 0; j < n2; ++j) dots[i * stride + j] = dot(rng);
    }
    std::vector<TwoNearest> rows(n1), cols(n2);
    for (int i = 0; i < n1; ++i) {
      for (int j = 0; j < n2; ++j) {
        const float d = dots[i * stride + j];
        if (d < 0) continue;
        rows[i].Add(d, j);
        cols[j].Add(d, i);
      }
    }
    TwoNearestScan scan(n1, n2);
    for (int start = 0; start < n1;) {
      const int count = std::min(n1 - start, block(rng));
      scan.AddRows(dots.data() + start * stride, stride, start, count);
      start += count;
    }
    const std::vector<TwoNearest> scanned_cols = scan.columns();
    for (int i = 0; i < n1; ++i) {
      ASSERT_EQ(scan.rows()[i].first, rows[i].first) << trial << " row " << i;
      ASSERT_EQ(scan.rows()[i].second, rows[i].second) << trial << " row " << i;
      ASSERT_EQ(scan.rows()[i].index, rows[i].index) << trial << " row " << i;
    }
    for (int j = 0; j < n2; ++j) {
      ASSERT_EQ(scanned_cols[j].first, cols[j].first) << trial << " col " << j;
      ASSERT_EQ(scanned_cols[j].second, cols[j].second)
          << trial << " col " << j;
      ASSERT_EQ(scanned_cols[j].index, cols[j].index) << trial << " col " << j;
    }
  }
}

}  // namespace
}  // namespace obsfm
