#include "obsfm/testing/synthetic_descriptors.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace obsfm {

Eigen::VectorXf RandomRootSift(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0, 1);
  Eigen::VectorXf v(128);
  for (int k = 0; k < 128; ++k) v[k] = u(rng) < 0.4f ? u(rng) : 0.0f;
  v[0] += 1e-3f;  // never all zero
  return (v / v.sum()).cwiseSqrt();
}

void QuantiseDescriptor(const Eigen::VectorXf& v, int row,
                        FeatureDescriptors* d) {
  const Eigen::VectorXf unit = v.normalized() * 512.0f;
  for (int k = 0; k < 128; ++k) {
    (*d)(row, k) =
        static_cast<uint8_t>(std::clamp(std::round(unit[k]), 0.0f, 255.0f));
  }
}

std::pair<FeatureDescriptors, FeatureDescriptors> SyntheticDescriptorPair(
    int n, unsigned seed, double shared, float noise) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> jitter(0, noise);
  FeatureDescriptors a(n, 128), b(n, 128);
  std::vector<Eigen::VectorXf> rows;
  for (int i = 0; i < n; ++i) {
    rows.push_back(RandomRootSift(rng));
    QuantiseDescriptor(rows.back(), i, &a);
  }
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  const int copies = static_cast<int>(shared * n);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXf v = i < copies ? rows[order[i]] : RandomRootSift(rng);
    if (i < copies) {
      for (int k = 0; k < 128; ++k) v[k] = std::max(0.0f, v[k] + jitter(rng));
    }
    QuantiseDescriptor(v, i, &b);
  }
  return {a, b};
}

}  // namespace obsfm
