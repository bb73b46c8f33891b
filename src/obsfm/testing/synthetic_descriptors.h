#pragma once

#include <Eigen/Core>
#include <random>
#include <utility>

#include "obsfm/scene/features.h"

namespace obsfm {

// A RootSIFT-like unit vector: sparse positive values, L1-normalised, the
// square root taken.
Eigen::VectorXf RandomRootSift(std::mt19937& rng);

// A unit vector as COLMAP quantises descriptors (x 512, rounded, at most
// 255) into row `row` of `d`.
void QuantiseDescriptor(const Eigen::VectorXf& v, int row,
                        FeatureDescriptors* d);

// Two sets of n descriptors: the first `shared` (a share) of the second
// are noisy copies (sigma `noise` a component) of rows of the first in
// shuffled order, the others unrelated.
std::pair<FeatureDescriptors, FeatureDescriptors> SyntheticDescriptorPair(
    int n, unsigned seed, double shared = 0.5, float noise = 0.02f);

}  // namespace obsfm
