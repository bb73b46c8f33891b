#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <vector>

#include "obsfm/io/database.h"
#include "obsfm/sfm/incremental/incremental_mapper.h"

namespace obsfm {

// The mapper's input from a database: cameras (their intrinsics as priors),
// images with keypoints, prior positions (ReadPriorPositions) and the
// sigmas of 4.x's position covariances (those images' ids in
// `sigmas_from_database`), the exposures of 4.x's frames of
// several images, the usable pairs and their tracks. `only_pairs` (pair
// ids), when given, restricts the pairs used (to map subsets of one
// database, e.g. the pairs of one selection method).
MapperInput LoadMapperInput(
    const Database& database, const std::set<uint64_t>* only_pairs = nullptr,
    std::optional<Eigen::Vector2d>* gps_origin = nullptr,
    const std::optional<Eigen::Vector2d>& origin = std::nullopt,
    std::set<int64_t>* sigmas_from_database = nullptr);

// The images' prior camera centres in local ENU metres (NaN: none).
// Geodetic positions (4.x's WGS84; 3.8 columns of a database not marked as
// obsfm's, without prior rotations, all latitudes and longitudes: COLMAP's
// GPS) are converted in the ENU frame at `origin` (latitude, longitude),
// else at their mean, returned in `gps_origin`, with a warning naming the
// database. A 4.x prior in a coordinate system obsfm cannot convert is
// dropped with a warning naming the image. `warn`: false for a second read.
std::vector<DbImage> ReadPriorPositions(
    const Database& database, std::optional<Eigen::Vector2d>* gps_origin,
    const std::optional<Eigen::Vector2d>& origin = std::nullopt,
    bool warn = true);

}  // namespace obsfm
