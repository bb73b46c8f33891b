#include "obsfm/pipeline/priors_stage.h"

#include <fmt/format.h>

#include <unordered_map>

#include "obsfm/priors/exif_reader.h"
#include "obsfm/util/error.h"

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

PriorBlock LoadPriors(const PriorsInput& input) {
  input.Check();
  if (input.pos_path.empty()) {
    // Images alone: everything from EXIF.
    const ExifBlock exif =
        ReadExifBlock(input.image_folder, input.options.num_threads);
    Rig rig = exif.rig;
    std::optional<double> ground = rig.ground_elevation;
    rig.ground_elevation.reset();
    if (!input.rig_path.empty()) rig = ReadRigFile(input.rig_path);
    return BuildPriorBlock(exif.pos, rig, input.options, input.image_folder,
                           ground);
  }

  PosData pos = ReadPosFile(input.pos_path);
  if (!input.rig_path.empty()) {
    const Rig rig = ReadRigFile(input.rig_path);
    return BuildPriorBlock(pos, rig, input.options, input.image_folder);
  }
  // POS + cameras from EXIF: each record takes the camera of its image.
  const ExifBlock exif =
      ReadExifBlock(input.image_folder, input.options.num_threads);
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
  std::string out =
      "image,camera,exposure,center_x,center_y,center_z,view_x,view_y,view_z,"
      "footprint_x,footprint_y,area_m2,clipped,valid,polygon_wkt\n";
  for (const ImagePrior& image : block.images) {
    const Eigen::Vector3d& c = image.pose.center;
    const Eigen::Vector3d v = image.pose.ViewingDirection();
    const Footprint& f = image.footprint;
    out += fmt::format(
        "\"{}\",{},{},{:.3f},{:.3f},{:.3f},{:.6f},{:.6f},{:.6f},{:.3f},{:.3f},"
        "{:.2f},{},{},\"{}\"\n",
        image.name, block.rig.cameras[image.camera].id, image.exposure, c.x(),
        c.y(), c.z(), v.x(), v.y(), v.z(), f.center.x(), f.center.y(), f.Area(),
        f.clipped ? 1 : 0, f.valid ? 1 : 0, f.polygon.ToWkt());
  }
  return out;
}

}  // namespace obsfm
