#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <vector>

#include "obsfm/io/database.h"
#include "obsfm/sfm/incremental/incremental_mapper.h"

namespace obsfm {

// The mapper's input from a database: cameras (their intrinsics as priors),
// images with keypoints and prior positions, the usable pairs and their
// tracks. `only_pairs` (pair ids), when given, restricts the pairs used (to
// map subsets of one database, e.g. the pairs of one selection method).
// Prior positions are metres in obsfm's local ENU frame; a database COLMAP
// made holds EXIF GPS degrees there (ReadPriorPositions): they are converted
// and the frame's origin (latitude, longitude) is put in `gps_origin`.
MapperInput LoadMapperInput(
    const Database& database, const std::set<uint64_t>* only_pairs = nullptr,
    std::optional<Eigen::Vector2d>* gps_origin = nullptr);

// The images' prior camera centres in local ENU metres (NaN: none). When
// the database is not marked as obsfm's, has no prior rotation and every
// prior position is a latitude and longitude, they are COLMAP's GPS
// (latitude, longitude, altitude): converted in an ENU frame at their mean,
// returned in `gps_origin`, with a warning naming the database.
std::vector<DbImage> ReadPriorPositions(
    const Database& database, std::optional<Eigen::Vector2d>* gps_origin);

}  // namespace obsfm
