#include "obsfm/matching/descriptor_products.h"

#include <cblas.h>
#include <immintrin.h>

#include <cstring>
#include <stdexcept>

namespace obsfm {
namespace {

constexpr int kDims = 128;
constexpr int kTile = 16;  // data descriptors in one 512-bit lane set
constexpr int kPanelRows = DescriptorProducts::kRowGranularity;
constexpr int kPanelCols = 32;  // data descriptors it keeps (two tiles)
constexpr int kGroups = kDims / 4;

std::ptrdiff_t RoundUp(std::ptrdiff_t n, std::ptrdiff_t multiple) {
  return (n + multiple - 1) / multiple * multiple;
}

bool CpuHasVnni() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  // __builtin_cpu_supports checks that the OS saves the zmm state too.
  return __builtin_cpu_supports("avx512f") &&
         __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512vnni");
#else
  return false;
#endif
}

DotKernel Resolve(DotKernel kernel) {
  if (kernel == DotKernel::kAuto) {
    return CpuHasVnni() ? DotKernel::kAvx512Vnni : DotKernel::kBlas;
  }
  if (!DotKernelSupported(kernel)) {
    throw std::invalid_argument("this CPU has no " + DotKernelName(kernel));
  }
  return kernel;
}

// The rows of a VNNI panel, for the micro-kernel's named accumulators (an
// array of vectors is spilled to the stack by GCC on every iteration).
#define OBSFM_PANEL_ROWS(X) X(0) X(1) X(2) X(3) X(4) X(5) X(6) X(7)

// One panel of kPanelRows queries (bytes x - 128 as int8: vpdpbusd takes one
// signed operand) against every pair of data tiles. The signed sum misses
// 128 times the data descriptor's byte sum, added back before the store;
// |sum| <= 128 * 255 * 128 fits int32.
__attribute__((target("avx512f,avx512bw,avx512vnni"))) void VnniPanel(
    const uint8_t* queries_signed, const uint8_t* packed,
    const int32_t* sums128, std::ptrdiff_t stride, float* out) {
  static_assert(kPanelRows == 8, "OBSFM_PANEL_ROWS names 8 rows");
  for (std::ptrdiff_t c = 0; c < stride; c += kPanelCols) {
    const uint8_t* tile0 = packed + c * kDims;
    const uint8_t* tile1 = tile0 + kTile * kDims;
#define OBSFM_DECLARE(r) \
  __m512i acc##r##a = _mm512_setzero_si512(), acc##r##b = acc##r##a;
    OBSFM_PANEL_ROWS(OBSFM_DECLARE)
#undef OBSFM_DECLARE
    for (int g = 0; g < kGroups; ++g) {
      const __m512i b0 = _mm512_loadu_si512(tile0 + 64 * g);
      const __m512i b1 = _mm512_loadu_si512(tile1 + 64 * g);
#define OBSFM_ACCUMULATE(r)                                    \
  {                                                            \
    int32_t word;                                              \
    std::memcpy(&word, queries_signed + (r)*kDims + 4 * g, 4); \
    const __m512i a = _mm512_set1_epi32(word);                 \
    acc##r##a = _mm512_dpbusd_epi32(acc##r##a, b0, a);         \
    acc##r##b = _mm512_dpbusd_epi32(acc##r##b, b1, a);         \
  }
      OBSFM_PANEL_ROWS(OBSFM_ACCUMULATE)
#undef OBSFM_ACCUMULATE
    }
    const __m512i s0 = _mm512_loadu_si512(sums128 + c);
    const __m512i s1 = _mm512_loadu_si512(sums128 + c + kTile);
#define OBSFM_STORE(r)                                                   \
  _mm512_storeu_ps(out + (r)*stride + c,                                 \
                   _mm512_cvtepi32_ps(_mm512_add_epi32(acc##r##a, s0))); \
  _mm512_storeu_ps(out + (r)*stride + c + kTile,                         \
                   _mm512_cvtepi32_ps(_mm512_add_epi32(acc##r##b, s1)));
    OBSFM_PANEL_ROWS(OBSFM_STORE)
#undef OBSFM_STORE
  }
}
#undef OBSFM_PANEL_ROWS

}  // namespace

std::string DotKernelName(DotKernel kernel) {
  switch (kernel) {
    case DotKernel::kAuto:
      return "auto";
    case DotKernel::kAvx512Vnni:
      return "avx512-vnni";
    case DotKernel::kBlas:
      return "blas";
  }
  return "unknown";
}

bool DotKernelSupported(DotKernel kernel) {
  return kernel != DotKernel::kAvx512Vnni || CpuHasVnni();
}

DescriptorProducts::DescriptorProducts(const FeatureDescriptors& data,
                                       DotKernel kernel)
    : kernel_(Resolve(kernel)),
      columns_(data.rows()),
      stride_(RoundUp(std::max<std::ptrdiff_t>(data.rows(), 1), kPanelCols)) {
  if (kernel_ == DotKernel::kBlas) {
    data_float_.resize(columns_ * kDims);
    for (std::ptrdiff_t k = 0; k < columns_ * kDims; ++k) {
      data_float_[k] = data.data()[k];
    }
    return;
  }
  packed_.assign(stride_ * kDims, 0);
  sums128_.assign(stride_, 0);
  for (std::ptrdiff_t j = 0; j < columns_; ++j) {
    uint8_t* lane =
        packed_.data() + (j / kTile) * kTile * kDims + (j % kTile) * 4;
    int32_t sum = 0;
    for (int g = 0; g < kGroups; ++g) {
      for (int t = 0; t < 4; ++t) {
        lane[64 * g + t] = data(j, 4 * g + t);
        sum += data(j, 4 * g + t);
      }
    }
    sums128_[j] = 128 * sum;
  }
}

void DescriptorProducts::Compute(const FeatureDescriptors& queries,
                                 std::ptrdiff_t start, std::ptrdiff_t count,
                                 std::vector<float>* block) const {
  if (start < 0 || count < 0 || start + count > queries.rows()) {
    throw std::out_of_range("DescriptorProducts: query rows out of range");
  }
  block->resize(RoundUp(std::max<std::ptrdiff_t>(count, 1), kPanelRows) *
                stride_);
  if (count == 0) return;
  if (kernel_ == DotKernel::kAvx512Vnni) {
    ComputeVnni(queries, start, count, block->data());
  } else {
    ComputeBlas(queries, start, count, block->data());
  }
}

void DescriptorProducts::ComputeVnni(const FeatureDescriptors& queries,
                                     std::ptrdiff_t start, std::ptrdiff_t count,
                                     float* out) const {
  uint8_t panel[kPanelRows * kDims];
  for (std::ptrdiff_t p = 0; p < count; p += kPanelRows) {
    const std::ptrdiff_t rows = std::min<std::ptrdiff_t>(kPanelRows, count - p);
    // Rows past the end are padding whose products nobody reads.
    std::memset(panel, 0x80, sizeof(panel));
    for (std::ptrdiff_t r = 0; r < rows; ++r) {
      const uint8_t* q = queries.data() + (start + p + r) * kDims;
      for (int k = 0; k < kDims; ++k) panel[r * kDims + k] = q[k] ^ 0x80;
    }
    VnniPanel(panel, packed_.data(), sums128_.data(), stride_,
              out + p * stride_);
  }
}

void DescriptorProducts::ComputeBlas(const FeatureDescriptors& queries,
                                     std::ptrdiff_t start, std::ptrdiff_t count,
                                     float* out) const {
  if (columns_ == 0) return;
  std::vector<float> a(count * kDims);
  const uint8_t* q = queries.data() + start * kDims;
  for (std::ptrdiff_t k = 0; k < count * kDims; ++k) a[k] = q[k];
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, static_cast<int>(count),
              static_cast<int>(columns_), kDims, 1.0f, a.data(), kDims,
              data_float_.data(), kDims, 0.0f, out, static_cast<int>(stride_));
}

}  // namespace obsfm
