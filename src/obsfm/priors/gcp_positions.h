#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "obsfm/priors/gcp_reader.h"

namespace obsfm {

// The GCP observations' positions in a local ENU frame (metres), one per
// observation of `file`, checked before any adjustment uses them: each must
// be a position on the Earth, at a ground height (-1000 m to 30 000 m above
// the datum) and, when `gnss_origin` (latitude, longitude) is given, within
// 50 km in 3D of it; two GCPs of the file may not share one position.
// Problems are InputErrors naming the file and line. The frame's origin is
// `gnss_origin`, else the mean of the GCPs; it is returned in `*origin`.
std::vector<Eigen::Vector3d> GcpPositionsInFrame(
    const GcpFile& file, const std::optional<Eigen::Vector2d>& gnss_origin,
    Eigen::Vector2d* origin);

}  // namespace obsfm
