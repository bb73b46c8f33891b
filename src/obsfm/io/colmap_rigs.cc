// COLMAP 4's rigs and frames of a model (rigs.txt, frames.txt and their
// binary twins).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <vector>

#include "obsfm/io/colmap_model.h"
#include "obsfm/io/little_endian.h"
#include "obsfm/scene/rigid_transform.h"
#include "obsfm/util/text_file.h"

namespace obsfm {
namespace {

struct ModelFrame {
  int64_t frame_id = -1;
  int64_t rig_id = -1;
  Rigid3d rig_from_world;
  std::vector<std::pair<int64_t, int64_t>> images;  // (camera, image)
};

struct ModelRigs {
  // rig id -> (reference camera, other cameras with sensor_from_rig).
  std::map<int64_t,
           std::pair<int64_t, std::vector<std::pair<int64_t, Rigid3d>>>>
      rigs;
  std::vector<ModelFrame> frames;
};

bool SamePose(const Rigid3d& a, const Rigid3d& b) {
  return a.rotation.angularDistance(b.rotation) < 1e-9 &&
         (a.translation - b.translation).norm() <
             1e-9 * (1 + a.translation.norm());
}

// The model's exposures as frames of one rig of its cameras, when the
// model holds each exposure's images in one rig pose (rig constraints):
// every registered image's camera has a cam_from_rig and every exposure's
// images agree with it. nullopt otherwise.
std::optional<ModelRigs> RigFrames(const Reconstruction& rec) {
  std::map<int64_t, std::vector<int64_t>> exposures;
  bool several = false;
  for (const int64_t id : rec.RegisteredImageIds()) {
    const SfmImage& image = rec.images.at(id);
    if (!rec.cam_from_rig.count(image.camera_id)) return std::nullopt;
    std::vector<int64_t>& e =
        exposures[image.exposure >= 0 ? image.exposure : -1 - id];
    e.push_back(id);
    several = several || e.size() > 1;
  }
  if (!several) return std::nullopt;
  ModelRigs out;
  int64_t ref = -1;
  for (const auto& [camera, pose] : rec.cam_from_rig) {
    if (ref < 0 && SamePose(pose, Rigid3d())) ref = camera;
  }
  if (ref < 0) return std::nullopt;
  auto& rig = out.rigs[1];
  rig.first = ref;
  for (const auto& [camera, pose] : rec.cam_from_rig) {
    if (camera != ref) rig.second.emplace_back(camera, pose);
  }
  for (const auto& [exposure, ids] : exposures) {
    ModelFrame frame;
    frame.rig_id = 1;
    const SfmImage& first = rec.images.at(ids.front());
    frame.rig_from_world = Compose(
        rec.cam_from_rig.at(first.camera_id).Inverse(), first.cam_from_world);
    for (const int64_t id : ids) {
      const SfmImage& image = rec.images.at(id);
      if (!SamePose(Compose(rec.cam_from_rig.at(image.camera_id),
                            frame.rig_from_world),
                    image.cam_from_world)) {
        return std::nullopt;
      }
      frame.images.emplace_back(image.camera_id, id);
    }
    out.frames.push_back(std::move(frame));
  }
  std::sort(out.frames.begin(), out.frames.end(),
            [](const ModelFrame& a, const ModelFrame& b) {
              return a.images.front().second < b.images.front().second;
            });
  for (size_t i = 0; i < out.frames.size(); ++i)
    out.frames[i].frame_id = static_cast<int64_t>(i) + 1;
  return out;
}

// Each camera its own rig, each image its own frame (what COLMAP 4 makes of
// a model without rigs).
ModelRigs OneRigPerCamera(const Reconstruction& rec) {
  ModelRigs out;
  for (const auto& [id, camera] : rec.cameras) out.rigs[id].first = id;
  for (const int64_t id : rec.RegisteredImageIds()) {
    const SfmImage& image = rec.images.at(id);
    out.frames.push_back(
        {id, image.camera_id, image.cam_from_world, {{image.camera_id, id}}});
  }
  return out;
}

void PutPose(std::string* out, const Rigid3d& p) {
  for (const double v : PoseNumbers(p)) PutLittleEndian<double>(out, v);
}

std::string PoseText(const Rigid3d& p) {
  return fmt::format("{:.17g}", fmt::join(PoseNumbers(p), " "));
}

}  // namespace

void WriteColmapRigsAndFrames(const Reconstruction& rec,
                              const std::string& folder) {
  const std::optional<ModelRigs> rig = RigFrames(rec);
  const ModelRigs m = rig ? *rig : OneRigPerCamera(rec);
  std::string rigs_txt =
      "# Rig calib list with one line of data per calib:\n"
      "#   RIG_ID, NUM_SENSORS, REF_SENSOR_TYPE, REF_SENSOR_ID, SENSORS[] as "
      "(SENSOR_TYPE, SENSOR_ID, HAS_POSE, [QW, QX, QY, QZ, TX, TY, TZ])\n";
  rigs_txt += fmt::format("# Number of rigs: {}\n", m.rigs.size());
  std::string rigs_bin;
  PutLittleEndian<uint64_t>(&rigs_bin, m.rigs.size());
  for (const auto& [id, r] : m.rigs) {
    rigs_txt +=
        fmt::format("{} {} CAMERA {}", id, r.second.size() + 1, r.first);
    PutLittleEndian<uint32_t>(&rigs_bin, static_cast<uint32_t>(id));
    PutLittleEndian<uint32_t>(&rigs_bin,
                              static_cast<uint32_t>(r.second.size() + 1));
    PutLittleEndian<int32_t>(&rigs_bin, 0);
    PutLittleEndian<uint32_t>(&rigs_bin, static_cast<uint32_t>(r.first));
    for (const auto& [camera, pose] : r.second) {
      rigs_txt += fmt::format(" CAMERA {} 1 {}", camera, PoseText(pose));
      PutLittleEndian<int32_t>(&rigs_bin, 0);
      PutLittleEndian<uint32_t>(&rigs_bin, static_cast<uint32_t>(camera));
      PutLittleEndian<uint8_t>(&rigs_bin, 1);
      PutPose(&rigs_bin, pose);
    }
    rigs_txt += "\n";
  }
  std::string frames_txt =
      "# Frame list with one line of data per frame:\n"
      "#   FRAME_ID, RIG_ID, RIG_FROM_WORLD[QW, QX, QY, QZ, TX, TY, TZ], "
      "NUM_DATA_IDS, DATA_IDS[] as (SENSOR_TYPE, SENSOR_ID, DATA_ID)\n";
  frames_txt += fmt::format("# Number of frames: {}\n", m.frames.size());
  std::string frames_bin;
  PutLittleEndian<uint64_t>(&frames_bin, m.frames.size());
  for (const ModelFrame& f : m.frames) {
    frames_txt += fmt::format("{} {} {} {}", f.frame_id, f.rig_id,
                              PoseText(f.rig_from_world), f.images.size());
    PutLittleEndian<uint32_t>(&frames_bin, static_cast<uint32_t>(f.frame_id));
    PutLittleEndian<uint32_t>(&frames_bin, static_cast<uint32_t>(f.rig_id));
    PutPose(&frames_bin, f.rig_from_world);
    PutLittleEndian<uint32_t>(&frames_bin,
                              static_cast<uint32_t>(f.images.size()));
    for (const auto& [camera, image] : f.images) {
      frames_txt += fmt::format(" CAMERA {} {}", camera, image);
      PutLittleEndian<int32_t>(&frames_bin, 0);
      PutLittleEndian<uint32_t>(&frames_bin, static_cast<uint32_t>(camera));
      PutLittleEndian<uint64_t>(&frames_bin, static_cast<uint64_t>(image));
    }
    frames_txt += "\n";
  }
  const std::filesystem::path dir(folder);
  std::filesystem::create_directories(dir);
  WriteFileAtomically((dir / "rigs.txt").string(), rigs_txt);
  WriteFileAtomically((dir / "frames.txt").string(), frames_txt);
  WriteFileAtomically((dir / "rigs.bin").string(), rigs_bin);
  WriteFileAtomically((dir / "frames.bin").string(), frames_bin);
}

}  // namespace obsfm
