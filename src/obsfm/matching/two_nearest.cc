#include "obsfm/matching/two_nearest.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>

namespace obsfm {
namespace {

// The best neighbour's index, or -1 when it fails the distance or the ratio
// test (on angular distances, as COLMAP; `candidates`: the size of the set
// searched, the ratio needing two).
int Accept(const MatchingOptions& options, const TwoNearest& b,
           size_t candidates) {
  constexpr float kUnit = 512.0f * 512.0f;
  if (b.index < 0) return -1;
  const double dist1 = std::acos(std::clamp(b.first / kUnit, -1.0f, 1.0f));
  const double dist2 = std::acos(std::clamp(b.second / kUnit, -1.0f, 1.0f));
  if (dist1 > options.max_distance) return -1;
  if (candidates > 1 && dist1 >= options.max_ratio * dist2) return -1;
  return b.index;
}

constexpr int kLanes = 16;

// TwoNearest::Add without a branch, so that it runs across SIMD lanes: a
// product above the first moves the first to the second (min(first, d) is
// then the first); a product at or below it only raises the second. A
// negative product changes nothing, since first and second start at -1.
inline void AddBranchless(float d, int j, float& first, float& second,
                          int& index) {
  second = std::max(second, std::min(first, d));
  index = d > first ? j : index;
  first = std::max(first, d);
}

// The end of a row's scan: the columns past the last full set of lanes
// (from `full` on), then the lanes' two nearest merged into `best`.
void FinishRow(const float* dots, int row, int full, int columns,
               const float* first, const float* second, const int* index,
               float* col_first, float* col_second, int* col_index,
               TwoNearest* best) {
  for (int j = full; j < columns; ++j) {
    AddBranchless(dots[j], row, col_first[j], col_second[j], col_index[j]);
    best->Add(dots[j], j);
  }
  for (int l = 0; l < kLanes; ++l) {
    best->Merge(TwoNearest{first[l], second[l], index[l]});
  }
}

// One row of products: its columns' states updated in place, its own two
// nearest kept per lane (columns j = lane mod kLanes) and merged at the end.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx512f", "avx2", "default")))
#endif
TwoNearest
ScanRow(const float* dots, int row, int columns, float* col_first,
        float* col_second, int* col_index) {
  float first[kLanes], second[kLanes];
  int index[kLanes];
  for (int l = 0; l < kLanes; ++l) {
    first[l] = second[l] = -1;
    index[l] = -1;
  }
  const int full = columns / kLanes * kLanes;
  for (int j0 = 0; j0 < full; j0 += kLanes) {
    for (int l = 0; l < kLanes; ++l) {
      const int j = j0 + l;
      const float d = dots[j];
      AddBranchless(d, row, col_first[j], col_second[j], col_index[j]);
      AddBranchless(d, j, first[l], second[l], index[l]);
    }
  }
  TwoNearest best;
  FinishRow(dots, row, full, columns, first, second, index, col_first,
            col_second, col_index, &best);
  return best;
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define OBSFM_HAS_AVX512_SCAN 1
bool CpuHasAvx512() { return __builtin_cpu_supports("avx512f"); }

// Four rows at once with AVX-512, the same updates as ScanRow: each
// column's state is loaded and stored once for the four rows (applied in
// row order) instead of once a row, the scan's main cost.
constexpr int kScanRows = 4;
__attribute__((target("avx512f"))) void ScanFourRowsAvx512(
    const float* dots, std::ptrdiff_t stride, int row, int columns,
    float* col_first, float* col_second, int* col_index, TwoNearest* bests) {
  __m512 rf[kScanRows], rs[kScanRows];
  __m512i ri[kScanRows];
  for (int q = 0; q < kScanRows; ++q) {
    rf[q] = rs[q] = _mm512_set1_ps(-1);
    ri[q] = _mm512_set1_epi32(-1);
  }
  const __m512i iota =
      _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const int full = columns / kLanes * kLanes;
  for (int j = 0; j < full; j += kLanes) {
    __m512 cf = _mm512_loadu_ps(col_first + j);
    __m512 cs = _mm512_loadu_ps(col_second + j);
    __m512i ci = _mm512_loadu_si512(col_index + j);
    const __m512i jv = _mm512_add_epi32(_mm512_set1_epi32(j), iota);
    for (int q = 0; q < kScanRows; ++q) {
      const __m512 d = _mm512_loadu_ps(dots + q * stride + j);
      const __mmask16 col_gt = _mm512_cmp_ps_mask(d, cf, _CMP_GT_OQ);
      cs = _mm512_max_ps(cs, _mm512_min_ps(cf, d));
      ci = _mm512_mask_mov_epi32(ci, col_gt, _mm512_set1_epi32(row + q));
      cf = _mm512_max_ps(cf, d);
      const __mmask16 row_gt = _mm512_cmp_ps_mask(d, rf[q], _CMP_GT_OQ);
      rs[q] = _mm512_max_ps(rs[q], _mm512_min_ps(rf[q], d));
      ri[q] = _mm512_mask_mov_epi32(ri[q], row_gt, jv);
      rf[q] = _mm512_max_ps(rf[q], d);
    }
    _mm512_storeu_ps(col_first + j, cf);
    _mm512_storeu_ps(col_second + j, cs);
    _mm512_storeu_si512(col_index + j, ci);
  }
  for (int q = 0; q < kScanRows; ++q) {
    float first[kLanes], second[kLanes];
    int index[kLanes];
    _mm512_storeu_ps(first, rf[q]);
    _mm512_storeu_ps(second, rs[q]);
    _mm512_storeu_si512(index, ri[q]);
    FinishRow(dots + q * stride, row + q, full, columns, first, second, index,
              col_first, col_second, col_index, &bests[q]);
  }
}
#else
#define OBSFM_HAS_AVX512_SCAN 0
#endif

}  // namespace

TwoNearestScan::TwoNearestScan(int rows, int columns)
    : rows_(rows),
      col_first_(columns, -1),
      col_second_(columns, -1),
      col_index_(columns, -1) {}

void TwoNearestScan::AddRows(const float* dots, std::ptrdiff_t stride,
                             int first_row, int count) {
  const int columns = static_cast<int>(col_index_.size());
  int r = 0;
#if OBSFM_HAS_AVX512_SCAN
  static const bool avx512 = CpuHasAvx512();
  for (; avx512 && r + kScanRows <= count; r += kScanRows) {
    ScanFourRowsAvx512(dots + r * stride, stride, first_row + r, columns,
                       col_first_.data(), col_second_.data(), col_index_.data(),
                       &rows_[first_row + r]);
  }
#endif
  for (; r < count; ++r) {
    rows_[first_row + r].Merge(ScanRow(dots + r * stride, first_row + r,
                                       columns, col_first_.data(),
                                       col_second_.data(), col_index_.data()));
  }
}

std::vector<TwoNearest> TwoNearestScan::columns() const {
  std::vector<TwoNearest> cols(col_index_.size());
  for (size_t j = 0; j < cols.size(); ++j) {
    cols[j] = TwoNearest{col_first_[j], col_second_[j], col_index_[j]};
  }
  return cols;
}

void TwoNearest::Merge(const TwoNearest& other) {
  // The second of the union is the larger of both seconds and the smaller
  // first; the first's index the lower one where both firsts are equal.
  const float second_of_union =
      std::max({second, other.second, std::min(first, other.first)});
  if (other.first > first || (other.first == first && other.index >= 0 &&
                              (index < 0 || other.index < index))) {
    index = other.index;
  }
  first = std::max(first, other.first);
  second = second_of_union;
}

FeatureMatches MatchesFromNeighbours(const MatchingOptions& options,
                                     const std::vector<TwoNearest>& rows,
                                     const std::vector<TwoNearest>& cols) {
  FeatureMatches matches;
  for (size_t i = 0; i < rows.size(); ++i) {
    const int j = Accept(options, rows[i], cols.size());
    if (j < 0) continue;
    if (options.cross_check &&
        Accept(options, cols[j], rows.size()) != static_cast<int>(i)) {
      continue;
    }
    matches.push_back({static_cast<uint32_t>(i), static_cast<uint32_t>(j)});
    if (matches.size() >= static_cast<size_t>(options.max_num_matches)) break;
  }
  return matches;
}

}  // namespace obsfm
