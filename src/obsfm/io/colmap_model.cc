#include "obsfm/io/colmap_model.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <filesystem>
#include <limits>
#include <sstream>

#include "obsfm/io/little_endian.h"
#include "obsfm/scene/colmap_camera.h"
#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"

namespace obsfm {

void WriteRollingShutterMotions(const Reconstruction& rec,
                                const std::string& folder) {
  const std::filesystem::path path =
      std::filesystem::path(folder) / "rolling_shutter.txt";
  std::string text =
      "# Rolling-shutter images, one line each: the pose in images.txt is the\n"
      "# pose when the middle row was read; row y was read at\n"
      "# t = READOUT_MS / 1000 * (y - HEIGHT / 2) / HEIGHT seconds, when a\n"
      "# camera-frame point x0 (at t = 0) was at Exp(W t) (x0 - V t).\n"
      "#   IMAGE_ID, NAME, READOUT_MS, WX, WY, WZ (rad/s), VX, VY, VZ (model\n"
      "#   units/s), HELD (1: held at zero by the adjustment)\n";
  size_t lines = 0;
  for (const int64_t id : rec.RegisteredImageIds()) {
    const SfmImage& image = rec.images.at(id);
    const SfmCamera& camera = rec.cameras.at(image.camera_id);
    if (!camera.RollingShutter()) continue;
    text += fmt::format("{} {} {:.17g} {:.17g} {}\n", id, image.name,
                        1000 * camera.readout_s, fmt::join(image.motion, " "),
                        image.motion_held ? 1 : 0);
    ++lines;
  }
  std::error_code ec;
  if (lines == 0) {
    std::filesystem::remove(path, ec);
    return;
  }
  WriteFileAtomically(path.string(), text);
}

void WriteColmapTextModel(const Reconstruction& rec,
                          const std::string& folder) {
  std::filesystem::create_directories(folder);
  std::string cameras =
      "# Camera list with one line of data per camera:\n"
      "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  cameras += fmt::format("# Number of cameras: {}\n", rec.cameras.size());
  for (const auto& [id, c] : rec.cameras) {
    const CameraIntrinsics& k = c.intrinsics;
    const CameraModelId model = ExportColmapModel(k, c.colmap_model);
    cameras +=
        fmt::format("{} {} {} {} {}\n", id, ColmapModelName(model), k.width,
                    k.height, fmt::join(ColmapParams(model, k), " "));
  }
  const std::vector<int64_t> registered = rec.RegisteredImageIds();
  size_t observations = 0;
  for (const int64_t id : registered) {
    observations += rec.images.at(id).NumPoints3D();
  }
  std::string images =
      "# Image list with two lines of data per image:\n"
      "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
      "#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
  images += fmt::format(
      "# Number of images: {}, mean observations per image: {}\n",
      registered.size(),
      registered.empty() ? 0.0 : double(observations) / registered.size());
  for (const int64_t id : registered) {
    const SfmImage& image = rec.images.at(id);
    const Eigen::Quaterniond& q = image.cam_from_world.rotation;
    const Eigen::Vector3d& t = image.cam_from_world.translation;
    images +=
        fmt::format("{} {} {} {} {} {} {} {} {} {}\n", id, q.w(), q.x(), q.y(),
                    q.z(), t.x(), t.y(), t.z(), image.camera_id, image.name);
    std::string line;
    for (size_t i = 0; i < image.points2D.size(); ++i) {
      if (i) line += ' ';
      line += fmt::format("{} {} {}", image.points2D[i].x(),
                          image.points2D[i].y(), image.point3D_ids[i]);
    }
    images += line + '\n';
  }
  std::string points =
      "# 3D point list with one line of data per point:\n"
      "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, "
      "POINT2D_IDX)\n";
  size_t track_total = 0;
  for (const auto& [id, p] : rec.points()) track_total += p.track.size();
  points += fmt::format(
      "# Number of points: {}, mean track length: {}\n", rec.points().size(),
      rec.points().empty() ? 0.0 : double(track_total) / rec.points().size());
  std::vector<int64_t> ids;
  for (const auto& [id, p] : rec.points()) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  for (const int64_t id : ids) {
    const SfmPoint& p = rec.point(id);
    points += fmt::format("{} {} {} {} {} {} {} {}", id, p.xyz.x(), p.xyz.y(),
                          p.xyz.z(), int(p.color[0]), int(p.color[1]),
                          int(p.color[2]), std::max(0.0, p.error));
    for (const TrackElement& e : p.track) {
      points += fmt::format(" {} {}", e.image_id, e.point2D_idx);
    }
    points += '\n';
  }
  const std::filesystem::path dir(folder);
  WriteFileAtomically((dir / "cameras.txt").string(), cameras);
  WriteFileAtomically((dir / "images.txt").string(), images);
  WriteFileAtomically((dir / "points3D.txt").string(), points);
}

namespace {

std::vector<int64_t> SortedPointIds(const Reconstruction& rec) {
  std::vector<int64_t> ids;
  for (const auto& [id, p] : rec.points()) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

}  // namespace

void WriteColmapBinaryModel(const Reconstruction& rec,
                            const std::string& folder) {
  std::filesystem::create_directories(folder);
  const std::filesystem::path dir(folder);
  std::string cameras;
  PutLittleEndian<uint64_t>(&cameras, rec.cameras.size());
  for (const auto& [id, c] : rec.cameras) {
    const CameraIntrinsics& k = c.intrinsics;
    PutLittleEndian<uint32_t>(&cameras, static_cast<uint32_t>(id));
    const CameraModelId model = ExportColmapModel(k, c.colmap_model);
    PutLittleEndian<int32_t>(&cameras, static_cast<int32_t>(model));
    PutLittleEndian<uint64_t>(&cameras, k.width);
    PutLittleEndian<uint64_t>(&cameras, k.height);
    for (const double v : ColmapParams(model, k))
      PutLittleEndian<double>(&cameras, v);
  }
  const std::vector<int64_t> registered = rec.RegisteredImageIds();
  std::string images;
  PutLittleEndian<uint64_t>(&images, registered.size());
  for (const int64_t id : registered) {
    const SfmImage& image = rec.images.at(id);
    const Eigen::Quaterniond& q = image.cam_from_world.rotation;
    const Eigen::Vector3d& t = image.cam_from_world.translation;
    PutLittleEndian<uint32_t>(&images, static_cast<uint32_t>(id));
    for (const double v : {q.w(), q.x(), q.y(), q.z(), t.x(), t.y(), t.z()}) {
      PutLittleEndian<double>(&images, v);
    }
    PutLittleEndian<uint32_t>(&images, static_cast<uint32_t>(image.camera_id));
    images.append(image.name);
    images.push_back('\0');
    PutLittleEndian<uint64_t>(&images, image.points2D.size());
    for (size_t i = 0; i < image.points2D.size(); ++i) {
      PutLittleEndian<double>(&images, image.points2D[i].x());
      PutLittleEndian<double>(&images, image.points2D[i].y());
      // COLMAP's invalid point id is the largest uint64.
      PutLittleEndian<uint64_t>(
          &images, image.point3D_ids[i] < 0
                       ? std::numeric_limits<uint64_t>::max()
                       : static_cast<uint64_t>(image.point3D_ids[i]));
    }
  }
  std::string points;
  const std::vector<int64_t> ids = SortedPointIds(rec);
  PutLittleEndian<uint64_t>(&points, ids.size());
  for (const int64_t id : ids) {
    const SfmPoint& p = rec.point(id);
    PutLittleEndian<uint64_t>(&points, static_cast<uint64_t>(id));
    for (int k = 0; k < 3; ++k) PutLittleEndian<double>(&points, p.xyz[k]);
    for (int k = 0; k < 3; ++k) PutLittleEndian<uint8_t>(&points, p.color[k]);
    PutLittleEndian<double>(&points, std::max(0.0, p.error));
    PutLittleEndian<uint64_t>(&points, p.track.size());
    for (const TrackElement& e : p.track) {
      PutLittleEndian<uint32_t>(&points, static_cast<uint32_t>(e.image_id));
      PutLittleEndian<uint32_t>(&points, e.point2D_idx);
    }
  }
  WriteFileAtomically((dir / "cameras.bin").string(), cameras);
  WriteFileAtomically((dir / "images.bin").string(), images);
  WriteFileAtomically((dir / "points3D.bin").string(), points);
}

namespace {

std::vector<std::string> Fields(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string f; in >> f;) out.push_back(f);
  return out;
}

double Number(const std::string& file, int line, const std::string& text) {
  const auto v = ParseFiniteDouble(text);
  if (!v) throw InputError(file, line, "'" + text + "' is not a number");
  return *v;
}

}  // namespace

Reconstruction ReadColmapTextModel(const std::string& folder) {
  const std::filesystem::path dir(folder);
  Reconstruction rec;
  static const std::map<std::string, int> kModels = {
      {"SIMPLE_PINHOLE", 0}, {"PINHOLE", 1}, {"SIMPLE_RADIAL", 2},
      {"RADIAL", 3},         {"OPENCV", 4},  {"FULL_OPENCV", 6}};
  {
    const std::string path = (dir / "cameras.txt").string();
    const TextFile file = TextFile::Read(path);
    for (size_t i = 0; i < file.lines.size(); ++i) {
      const std::string& line = file.lines[i];
      if (line.empty() || line[0] == '#') continue;
      const auto f = Fields(line);
      const int n = static_cast<int>(i) + 1;
      if (f.size() < 4 || !kModels.count(f[1])) {
        throw InputError(path, n,
                         "expected CAMERA_ID MODEL WIDTH HEIGHT "
                         "PARAMS with a supported model");
      }
      SfmCamera camera;
      camera.camera_id = static_cast<int64_t>(Number(path, n, f[0]));
      const int width = static_cast<int>(Number(path, n, f[2]));
      const int height = static_cast<int>(Number(path, n, f[3]));
      std::vector<double> params;
      for (size_t k = 4; k < f.size(); ++k)
        params.push_back(Number(path, n, f[k]));
      try {
        camera.intrinsics =
            IntrinsicsFromColmap(kModels.at(f[1]), params, width, height);
      } catch (const std::exception& e) {
        throw InputError(path, n, e.what());
      }
      rec.cameras[camera.camera_id] = camera;
    }
  }
  {
    const std::string path = (dir / "images.txt").string();
    const TextFile file = TextFile::Read(path);
    bool header = true;
    SfmImage* current = nullptr;
    for (size_t i = 0; i < file.lines.size(); ++i) {
      const std::string& line = file.lines[i];
      if (!line.empty() && line[0] == '#') continue;
      const int n = static_cast<int>(i) + 1;
      const auto f = Fields(line);
      if (header) {
        if (f.empty()) continue;
        if (f.size() < 10) {
          throw InputError(path, n,
                           "expected IMAGE_ID QW QX QY QZ TX TY TZ "
                           "CAMERA_ID NAME");
        }
        SfmImage image;
        image.image_id = static_cast<int64_t>(Number(path, n, f[0]));
        image.cam_from_world.rotation =
            Eigen::Quaterniond(Number(path, n, f[1]), Number(path, n, f[2]),
                               Number(path, n, f[3]), Number(path, n, f[4]));
        image.cam_from_world.translation = {Number(path, n, f[5]),
                                            Number(path, n, f[6]),
                                            Number(path, n, f[7])};
        image.camera_id = static_cast<int64_t>(Number(path, n, f[8]));
        if (!rec.cameras.count(image.camera_id)) {
          throw InputError(path, n, "unknown camera " + f[8]);
        }
        image.name =
            line.substr(line.find(f[9], line.find(f[8]) + f[8].size()));
        image.registered = true;
        current = &rec.images[image.image_id];
        *current = std::move(image);
        header = false;
      } else {
        if (f.size() % 3 != 0) {
          throw InputError(path, n, "expected (X, Y, POINT3D_ID) triples");
        }
        for (size_t k = 0; k < f.size(); k += 3) {
          current->points2D.emplace_back(Number(path, n, f[k]),
                                         Number(path, n, f[k + 1]));
          current->point3D_ids.push_back(-1);
        }
        header = true;
      }
    }
  }
  {
    const std::string path = (dir / "points3D.txt").string();
    const TextFile file = TextFile::Read(path);
    for (size_t i = 0; i < file.lines.size(); ++i) {
      const std::string& line = file.lines[i];
      if (line.empty() || line[0] == '#') continue;
      const int n = static_cast<int>(i) + 1;
      const auto f = Fields(line);
      if (f.size() < 8 || (f.size() - 8) % 2 != 0) {
        throw InputError(path, n,
                         "expected POINT3D_ID X Y Z R G B ERROR "
                         "TRACK[]");
      }
      std::vector<TrackElement> track;
      for (size_t k = 8; k < f.size(); k += 2) {
        TrackElement e{static_cast<int64_t>(Number(path, n, f[k])),
                       static_cast<uint32_t>(Number(path, n, f[k + 1]))};
        auto it = rec.images.find(e.image_id);
        if (it == rec.images.end() ||
            e.point2D_idx >= it->second.points2D.size()) {
          throw InputError(path, n, "track names an unknown image or point");
        }
        track.push_back(e);
      }
      const int64_t id = rec.AddPoint(
          {Number(path, n, f[1]), Number(path, n, f[2]), Number(path, n, f[3])},
          track);
      SfmPoint& p = rec.mutable_point(id);
      for (int c = 0; c < 3; ++c) {
        p.color[c] = static_cast<uint8_t>(Number(path, n, f[4 + c]));
      }
      p.error = Number(path, n, f[7]);
    }
  }
  return rec;
}

void WritePointsPly(const Reconstruction& rec, const std::string& path) {
  std::string out = fmt::format(
      "ply\nformat binary_little_endian 1.0\nelement vertex {}\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "end_header\n",
      rec.points().size());
  std::vector<int64_t> ids;
  for (const auto& [id, p] : rec.points()) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  for (const int64_t id : ids) {
    const SfmPoint& p = rec.point(id);
    const float xyz[3] = {float(p.xyz.x()), float(p.xyz.y()), float(p.xyz.z())};
    out.append(reinterpret_cast<const char*>(xyz), sizeof(xyz));
    out.append(reinterpret_cast<const char*>(p.color.data()), 3);
  }
  WriteFileAtomically(path, out);
}

}  // namespace obsfm
