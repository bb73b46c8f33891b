#include "obsfm/pipeline/priors_stage.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <iterator>
#include <unordered_map>

#include "obsfm/image/image_file.h"
#include "obsfm/priors/exif_reader.h"
#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/threading.h"

namespace obsfm {

void PriorsInput::Check() const {
  if (pos_path.empty() && image_folder.empty()) {
    throw InputError(
        "give --pos (a POS file) or --images (a folder with "
        "GPS-tagged images)");
  }
  if (!pos_path.empty() && rig_path.empty() && image_folder.empty()) {
    throw InputError(
        "--pos needs --rig, or --images to read the cameras "
        "from EXIF");
  }
}

void CheckRigImageSizes(const Rig& rig,
                        const std::vector<std::pair<std::string, int>>& images,
                        const PriorsInput& input) {
  std::vector<bool> checked(rig.cameras.size(), false);
  for (const auto& [name, index] : images) {
    if (checked[index]) continue;
    ImageFileInfo info;
    try {
      info = InspectImageFile(
          (std::filesystem::path(input.image_folder) / name).string(),
          input.options.image);
    } catch (const InputError&) {
      continue;  // skipped with its own warning; the next image tells
    }
    checked[index] = true;
    const RigCamera& camera = rig.cameras[index];
    const CameraIntrinsics& k = camera.intrinsics;
    if (info.width == k.width && info.height == k.height) continue;
    throw InputError(
        input.rig_path, 0,
        fmt::format("camera \"{}\" is {} x {} px, but its image {} is {} x {} "
                    "px: give the rig file the images' size (and intrinsics "
                    "in their pixels)",
                    EchoText(camera.id, 40), k.width, k.height,
                    EchoText(name, 80), info.width, info.height));
  }
}

namespace {

// A block built from a rig file over an image folder, its sizes checked.
PriorBlock CheckedBlock(PriorBlock block, const PriorsInput& input) {
  if (input.rig_path.empty() || input.image_folder.empty()) return block;
  std::vector<std::pair<std::string, int>> images;
  for (const ImagePrior& image : block.images) {
    images.emplace_back(image.name, image.camera);
  }
  CheckRigImageSizes(block.rig, images, input);
  return block;
}

}  // namespace

PriorBlock PriorsFromExif(const ExifBlock& exif, const PriorsInput& input) {
  Rig rig = exif.rig;
  const std::optional<double> ground = rig.ground_elevation;
  rig.ground_elevation.reset();
  if (!input.rig_path.empty()) rig = ReadRigFile(input.rig_path);
  return CheckedBlock(
      BuildPriorBlock(exif.pos, rig, input.options, input.image_folder, ground),
      input);
}

PriorBlock LoadPriors(const PriorsInput& input) {
  input.Check();
  if (input.pos_path.empty()) {
    // Images alone: everything from EXIF.
    const ExifBlock exif =
        ReadExifBlock(input.image_folder,
                      {input.options.num_threads, true, input.options.image});
    return PriorsFromExif(exif, input);
  }

  PosData pos = ReadPosFile(input.pos_path);
  if (!input.rig_path.empty()) {
    const Rig rig = ReadRigFile(input.rig_path);
    return CheckedBlock(
        BuildPriorBlock(pos, rig, input.options, input.image_folder), input);
  }
  // POS + cameras from EXIF: each record takes the camera of its image.
  const ExifBlock exif =
      ReadExifBlock(input.image_folder,
                    {input.options.num_threads, false, input.options.image});
  std::unordered_map<std::string, std::string> camera_of;
  for (const PosRecord& r : exif.pos.records) camera_of[r.image] = r.camera;
  for (PosRecord& r : pos.records) {
    const auto it = camera_of.find(r.image);
    if (it == camera_of.end()) {
      throw InputError(pos.source, r.line,
                       fmt::format("image \"{}\" is not in the image folder {}",
                                   r.image, input.image_folder));
    }
    if (!r.camera.empty() && r.camera != it->second) {
      throw InputError(pos.source, r.line,
                       fmt::format("camera \"{}\" is not a camera of the image "
                                   "EXIF (give --rig)",
                                   r.camera));
    }
    r.camera = it->second;
  }
  Rig rig = exif.rig;
  std::optional<double> ground = rig.ground_elevation;
  rig.ground_elevation.reset();
  return BuildPriorBlock(pos, rig, input.options, input.image_folder, ground);
}

std::string FootprintsToCsv(const PriorBlock& block) {
  const size_t n = block.images.size();
  // Formatted in parallel chunks: a 1M-image block is a 150 MB file.
  constexpr size_t kChunk = 4096;
  std::vector<std::string> chunks((n + kChunk - 1) / kChunk);
  ParallelFor(chunks.size(), 0, [&](size_t begin, size_t end) {
    for (size_t c = begin; c < end; ++c) {
      std::string& out = chunks[c];
      out.reserve(kChunk * 200);
      auto it = std::back_inserter(out);
      for (size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
        const ImagePrior& image = block.images[i];
        const Eigen::Vector3d& p = image.pose.center;
        const Eigen::Vector3d v = image.pose.ViewingDirection();
        const Footprint& f = image.footprint;
        fmt::format_to(it,
                       "\"{}\",{},{},{:.3f},{:.3f},{:.3f},{:.6f},{:.6f},{:.6f},"
                       "{:.3f},{:.3f},{:.2f},{:d},{:d},\"{}\"\n",
                       image.name, block.rig.cameras[image.camera].id,
                       image.exposure, p.x(), p.y(), p.z(), v.x(), v.y(), v.z(),
                       f.center.x(), f.center.y(), f.Area(), f.clipped, f.valid,
                       f.polygon.ToWkt());
      }
    }
  });
  std::string out =
      "image,camera,exposure,center_x,center_y,center_z,view_x,view_y,view_z,"
      "footprint_x,footprint_y,area_m2,clipped,valid,polygon_wkt\n";
  size_t total = out.size();
  for (const auto& chunk : chunks) total += chunk.size();
  out.reserve(total);
  for (const auto& chunk : chunks) out += chunk;
  return out;
}

}  // namespace obsfm
