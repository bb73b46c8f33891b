#pragma once

#include <string>

namespace obsfm {

// The first difference between two COLMAP databases' contents (cameras,
// images, keypoints, descriptors, matches, two-view geometries; rows by
// key, row order aside), as "table: what"; "" when they hold the same.
std::string DatabaseDifference(const std::string& path_a,
                               const std::string& path_b);

}  // namespace obsfm
