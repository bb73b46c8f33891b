#pragma once

#include <cstddef>
#include <vector>

#include "obsfm/matching/matcher.h"

namespace obsfm {

// The two largest dot products of one descriptor against a set, and the
// index of the largest: what every matcher backend computes before the
// same COLMAP rule (MatchesFromNeighbours). Dot products of uint8 RootSIFT
// descriptors are integers below 2^23, exact in float.
struct TwoNearest {
  float first = -1, second = -1;  // -1: no candidate
  int index = -1;                 // of `first`; the lowest one on ties

  // A candidate in increasing index order.
  void Add(float dot, int j) {
    if (dot > first) {
      second = first;
      first = dot;
      index = j;
    } else if (dot > second) {
      second = dot;
    }
  }
  // The union of two candidate sets, in any order (the GPU's partials):
  // the same result as Add over all of them in index order.
  void Merge(const TwoNearest& other);
};

// The two nearest of every row and every column of a dot matrix given in
// blocks of rows, row-major, the rows in increasing order over the calls:
// the same as TwoNearest::Add over each row and column in index order, with
// SIMD across columns (run-time dispatch: AVX-512, AVX2, baseline). A
// negative product is no candidate (off the epipolar band).
class TwoNearestScan {
 public:
  TwoNearestScan(int rows, int columns);
  // Rows first_row.. first_row + count - 1, `stride` floats apart.
  void AddRows(const float* dots, std::ptrdiff_t stride, int first_row,
               int count);
  const std::vector<TwoNearest>& rows() const { return rows_; }
  std::vector<TwoNearest> columns() const;

 private:
  std::vector<TwoNearest> rows_;
  // The columns' state, one array a field so that it vectorises.
  std::vector<float> col_first_, col_second_;
  std::vector<int> col_index_;
};

// COLMAP 3.8's rule on the bests of every row (descriptors 1 against 2)
// and every column (2 against 1): the best neighbour within max_distance
// (radians, acos(dot / 512^2)) whose distance is below max_ratio times the
// second best's, kept when the reverse best agrees (cross_check); at most
// max_num_matches, the first in row order.
FeatureMatches MatchesFromNeighbours(const MatchingOptions& options,
                                     const std::vector<TwoNearest>& rows,
                                     const std::vector<TwoNearest>& cols);

}  // namespace obsfm
