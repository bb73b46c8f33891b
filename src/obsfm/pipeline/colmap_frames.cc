#include "obsfm/pipeline/colmap_frames.h"

#include <map>
#include <utility>

#include "obsfm/scene/rigid_transform.h"

namespace obsfm {
namespace {

// cam_from_platform of a rig camera.
Rigid3d CamFromPlatform(const RigCamera& camera) {
  const Eigen::Matrix3d r = camera.PlatformFromCamera().transpose();
  return {Eigen::Quaterniond(r), -(r * camera.lever_arm)};
}

// Whether the images form rig exposures: some exposure holds several.
bool HasRigExposures(const std::vector<FrameImage>& images) {
  std::map<int, int> sizes;
  for (const FrameImage& i : images) {
    if (i.exposure >= 0 && ++sizes[i.exposure] > 1) return true;
  }
  return false;
}

}  // namespace

Rigid3d SensorFromRig(const Rig& rig, int ref, int camera) {
  return Compose(CamFromPlatform(rig.cameras[camera]),
                 CamFromPlatform(rig.cameras[ref]).Inverse());
}

void WriteRigsAndFrames(Database& db, const Rig& rig,
                        const std::vector<int64_t>& camera_ids,
                        const std::vector<FrameImage>& images) {
  std::map<int, int64_t> rig_of;  // rig camera -> database rig
  std::vector<int> without;
  for (size_t c = 0; c < camera_ids.size(); ++c) {
    if (camera_ids[c] < 0) continue;
    if (const auto r = db.RigOfCamera(camera_ids[c])) {
      rig_of[static_cast<int>(c)] = *r;
    } else {
      without.push_back(static_cast<int>(c));
    }
  }
  if (without.size() > 1 && HasRigExposures(images)) {
    DbRig r;
    r.ref_camera_id = camera_ids[without.front()];
    for (size_t k = 1; k < without.size(); ++k) {
      r.cameras.emplace_back(camera_ids[without[k]],
                             SensorFromRig(rig, without.front(), without[k]));
    }
    const int64_t id = db.WriteRig(r);
    for (const int c : without) rig_of[c] = id;
  } else {
    for (const int c : without) {
      DbRig r;
      r.ref_camera_id = camera_ids[c];
      rig_of[c] = db.WriteRig(r);
    }
  }
  // One frame per exposure and rig, in the order of the images.
  std::map<std::pair<int64_t, int>, size_t> frame_of;
  std::vector<DbFrame> frames;
  for (const FrameImage& i : images) {
    const int64_t r = rig_of.at(i.camera);
    if (i.exposure >= 0) {
      const auto [it, fresh] =
          frame_of.try_emplace({r, i.exposure}, frames.size());
      if (fresh) frames.push_back({-1, r, {}});
      frames[it->second].image_ids.push_back(i.image_id);
    } else {
      frames.push_back({-1, r, {i.image_id}});
    }
  }
  for (const DbFrame& f : frames) db.WriteFrame(f);
}

}  // namespace obsfm
