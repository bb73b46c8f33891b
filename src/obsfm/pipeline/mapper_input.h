#pragma once

#include <cstdint>
#include <set>

#include "obsfm/io/database.h"
#include "obsfm/sfm/incremental_mapper.h"

namespace obsfm {

// The mapper's input from a database: cameras (their intrinsics as priors),
// images with keypoints and prior positions, the usable pairs and their
// tracks. `only_pairs` (pair ids), when given, restricts the pairs used (to
// map subsets of one database, e.g. the pairs of one selection method).
MapperInput LoadMapperInput(const Database& database,
                            const std::set<uint64_t>* only_pairs = nullptr);

}  // namespace obsfm
