#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "obsfm/scene/features.h"

namespace obsfm {

// How the dot products of two descriptor sets are computed. Every kernel
// gives the same products: sums of uint8 products stay below 2^23, exact in
// int32 and in float whatever the order of the sums.
enum class DotKernel {
  kAuto,        // the fastest this CPU runs, chosen at run time
  kAvx512Vnni,  // own kernel: AVX-512 VNNI int8 dot products
  kBlas,        // float GEMM of the BLAS (OpenBLAS dispatches by CPU itself)
};

std::string DotKernelName(DotKernel kernel);
// Whether this CPU (and its OS) runs `kernel`; kAuto and kBlas always.
bool DotKernelSupported(DotKernel kernel);

// The dot products of query descriptors with one fixed set (the data),
// in row blocks: the data is packed once for the kernel, then each block of
// queries gives a row-major matrix of count x data.rows() floats. Not
// thread-safe; cheap to build, so one per pair and thread.
class DescriptorProducts {
 public:
  // Throws std::invalid_argument for a kernel this CPU cannot run.
  explicit DescriptorProducts(const FeatureDescriptors& data,
                              DotKernel kernel = DotKernel::kAuto);

  // Query blocks of a multiple of this many rows leave no kernel work idle
  // (the VNNI micro-kernel keeps 8 query rows by 32 data descriptors in its
  // registers).
  static constexpr int kRowGranularity = 8;

  DotKernel kernel() const { return kernel_; }
  // Floats from one row of a block to the next (data.rows() rounded up).
  std::ptrdiff_t stride() const { return stride_; }

  // The products of queries.row(start + r) with data.row(j) at
  // (*block)[r * stride() + j], for r < count and j < data.rows(); the
  // block is resized as needed and holds padding beyond those.
  void Compute(const FeatureDescriptors& queries, std::ptrdiff_t start,
               std::ptrdiff_t count, std::vector<float>* block) const;

 private:
  void ComputeVnni(const FeatureDescriptors& queries, std::ptrdiff_t start,
                   std::ptrdiff_t count, float* out) const;
  void ComputeBlas(const FeatureDescriptors& queries, std::ptrdiff_t start,
                   std::ptrdiff_t count, float* out) const;

  DotKernel kernel_;
  std::ptrdiff_t columns_ = 0;
  std::ptrdiff_t stride_ = 0;
  // kAvx512Vnni: the data in 16-descriptor tiles, four bytes of each
  // descriptor per 32-bit lane, and 128 times each descriptor's byte sum.
  std::vector<uint8_t> packed_;
  std::vector<int32_t> sums128_;
  // kBlas: the data as floats, row-major.
  std::vector<float> data_float_;
};

}  // namespace obsfm
