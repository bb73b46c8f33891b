#pragma once

#include <cstdint>
#include <vector>

#include "obsfm/io/database.h"
#include "obsfm/priors/rig.h"
#include "obsfm/scene/reconstruction.h"

namespace obsfm {

// An image written to the database now: its id, its rig camera (index in
// Rig::cameras) and its exposure (images of one rig exposure share it; -1:
// alone).
struct FrameImage {
  int64_t image_id = -1;
  int camera = 0;
  int exposure = -1;
};

// Rig camera `camera`'s pose in the frame of rig camera `ref`, COLMAP 4's
// sensor_from_rig: from both mounts and lever arms.
Rigid3d SensorFromRig(const Rig& rig, int ref, int camera);

// COLMAP 4's rigs and frames of `images` (Database::UsesFrames): a camera
// already in a rig keeps it; the others of a rig file of several cameras
// whose exposures hold several images become one rig (the first of them its
// reference), else each camera its own; each exposure a frame, each lone
// image one. `camera_ids`: the database camera of each rig camera (-1:
// none written).
void WriteRigsAndFrames(Database& db, const Rig& rig,
                        const std::vector<int64_t>& camera_ids,
                        const std::vector<FrameImage>& images);

}  // namespace obsfm
