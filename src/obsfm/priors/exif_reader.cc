#include "obsfm/priors/exif_reader.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exiv2/exiv2.hpp>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "obsfm/image/image_file.h"
#include "obsfm/priors/readout_table.h"
#include "obsfm/util/error.h"
#include "obsfm/util/logging.h"
#include "obsfm/util/median.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/threading.h"

namespace fs = std::filesystem;

namespace obsfm {

std::optional<double> ExifCaptureTime(const std::string& date_time,
                                      const std::string& sub_seconds) {
  int y, mo, d, h, mi, sec;
  char tail = 0;
  if (std::sscanf(date_time.c_str(), "%4d:%2d:%2d %2d:%2d:%2d%c", &y, &mo, &d,
                  &h, &mi, &sec, &tail) != 6 ||
      date_time.size() != 19) {
    return std::nullopt;
  }
  if (y < 1970 || y > 9999 || mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 ||
      mi > 59 || sec > 60 || h < 0 || mi < 0 || sec < 0) {
    return std::nullopt;
  }
  // Days since 1970-01-01 of the civil date (the proleptic Gregorian
  // calendar, by eras of 400 years).
  const int yy = y - (mo <= 2);
  const int era = yy / 400;
  const int yoe = yy - era * 400;
  const int doy = (153 * (mo + (mo > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const int doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  const double days = era * 146097.0 + doe - 719468;
  double fraction = 0, scale = 0.1;
  for (const char c : sub_seconds) {
    if (c == ' ') break;
    if (c < '0' || c > '9') return std::nullopt;
    fraction += (c - '0') * scale;
    scale /= 10;
  }
  return days * 86400.0 + h * 3600.0 + mi * 60.0 + sec + fraction;
}

void ExifBlockOptions::Check() const {
  if (num_threads < 0) throw std::invalid_argument("num_threads must be >= 0");
  image.Check();
}
namespace {

std::optional<double> ExifNumber(const Exiv2::ExifData& exif, const char* key,
                                 long component = 0) {
  const auto it = exif.findKey(Exiv2::ExifKey(key));
  if (it == exif.end() || it->count() <= component) return std::nullopt;
  const Exiv2::Rational r = it->toRational(component);
  if (r.second == 0) return std::nullopt;
  return static_cast<double>(r.first) / r.second;
}

std::optional<std::string> ExifString(const Exiv2::ExifData& exif,
                                      const char* key) {
  const auto it = exif.findKey(Exiv2::ExifKey(key));
  if (it == exif.end()) return std::nullopt;
  return std::string(Trim(it->toString()));
}

// Degrees from an EXIF GPS (deg, min, sec) triple and its N/S/E/W reference.
std::optional<double> GpsAngle(const Exiv2::ExifData& exif, const char* key,
                               const char* ref_key, char negative_ref) {
  const auto d = ExifNumber(exif, key, 0), m = ExifNumber(exif, key, 1),
             s = ExifNumber(exif, key, 2);
  if (!d || !m || !s) return std::nullopt;
  double value = *d + *m / 60.0 + *s / 3600.0;
  const auto ref = ExifString(exif, ref_key);
  if (ref && !ref->empty() && std::toupper((*ref)[0]) == negative_ref) {
    value = -value;
  }
  return value;
}

std::optional<double> XmpNumber(const Exiv2::XmpData& xmp, const char* key) {
  const auto it = xmp.findKey(Exiv2::XmpKey(key));
  if (it == xmp.end()) return std::nullopt;
  return ParseFiniteDouble(it->toString());
}

std::optional<Eigen::Vector3d> XmpAngles(const Exiv2::XmpData& xmp,
                                         const char* prefix) {
  const auto yaw = XmpNumber(xmp, (std::string(prefix) + "YawDegree").c_str());
  const auto pitch =
      XmpNumber(xmp, (std::string(prefix) + "PitchDegree").c_str());
  const auto roll =
      XmpNumber(xmp, (std::string(prefix) + "RollDegree").c_str());
  if (!yaw || !pitch || !roll) return std::nullopt;
  return Eigen::Vector3d(*yaw, *pitch, *roll);
}

// XMP Camera:LineReadoutTime, milliseconds: a value that is there but no
// finite number is refused, not taken for a global shutter.
std::optional<double> XmpReadoutMs(const Exiv2::XmpData& xmp,
                                   const std::string& path) {
  // By the property's name: a key naming a prefix Exiv2 has not registered
  // is an error, and writers' prefixes for the namespace vary.
  const auto it = std::find_if(xmp.begin(), xmp.end(), [](const auto& d) {
    return d.tagName() == "LineReadoutTime";
  });
  if (it == xmp.end()) return std::nullopt;
  const std::string text = it->toString();
  const auto value = ParseFiniteDouble(text);
  if (!value) {
    throw InputError(path, 0,
                     fmt::format("XMP Camera:LineReadoutTime \"{}\" is not a "
                                 "finite number of milliseconds",
                                 EchoText(text, 40)));
  }
  return value;
}

// Out-of-range positions and angles are refused as the POS reader refuses
// them: one latitude of 100.8 moved the block's local origin and left every
// footprint invalid without a word.
void CheckRanges(const ImageMetadata& m) {
  const auto refuse = [&](const std::string& what, double value,
                          const std::string& range) {
    throw InputError(m.path, 0,
                     fmt::format("{} {} is out of range {}", what,
                                 ShortNumber(value), range));
  };
  if (m.latitude && std::abs(*m.latitude) > 90) {
    refuse("EXIF GPS latitude", *m.latitude, "[-90, 90]");
  }
  if (m.longitude && std::abs(*m.longitude) > 180) {
    refuse("EXIF GPS longitude", *m.longitude, "[-180, 180]");
  }
  // Dead Sea shore to the edge of the stratosphere.
  for (const auto& [what, value] :
       {std::pair{"EXIF GPS altitude", m.altitude},
        std::pair{"XMP RelativeAltitude", m.relative_altitude},
        std::pair{"XMP AbsoluteAltitude", m.absolute_altitude}}) {
    if (value && (*value < -1000 || *value > 50000)) {
      refuse(what, *value, "[-1000, 50000] m");
    }
  }
  if (m.readout_ms && !(*m.readout_ms >= 0 && *m.readout_ms <= 1000)) {
    refuse("XMP Camera:LineReadoutTime", *m.readout_ms, "[0, 1000] ms");
  }
  for (const auto& [what, angles] : {std::pair{"XMP gimbal", m.gimbal_ypr},
                                     std::pair{"XMP flight", m.flight_ypr}}) {
    if (!angles) continue;
    static const char* kNames[3] = {"yaw", "pitch", "roll"};
    for (int k = 0; k < 3; ++k) {
      if (std::abs((*angles)[k]) > 360) {
        refuse(fmt::format("{} {}", what, kNames[k]), (*angles)[k],
               "[-360, 360] deg");
      }
    }
  }
}

}  // namespace

ImageMetadata ReadImageMetadata(const std::string& path,
                                const std::string& name,
                                const ImageReadOptions& image_options) {
  ImageMetadata meta;
  meta.path = path;
  meta.name = name;
  // The size from the header: decoding every image to learn it took
  // minutes on a block and gigabytes on a decompression bomb.
  const ImageFileInfo info = InspectImageFile(path, image_options);
  meta.width = info.width;
  meta.height = info.height;

  try {
    auto image = Exiv2::ImageFactory::open(path);
    image->readMetadata();
    const Exiv2::ExifData& exif = image->exifData();
    const Exiv2::XmpData& xmp = image->xmpData();

    meta.make = ExifString(exif, "Exif.Image.Make").value_or("");
    meta.model = ExifString(exif, "Exif.Image.Model").value_or("");
    if (auto o = ExifNumber(exif, "Exif.Image.Orientation")) {
      meta.orientation = static_cast<int>(*o);
    }
    meta.latitude = GpsAngle(exif, "Exif.GPSInfo.GPSLatitude",
                             "Exif.GPSInfo.GPSLatitudeRef", 'S');
    meta.longitude = GpsAngle(exif, "Exif.GPSInfo.GPSLongitude",
                              "Exif.GPSInfo.GPSLongitudeRef", 'W');
    meta.altitude = ExifNumber(exif, "Exif.GPSInfo.GPSAltitude");
    if (meta.altitude) {
      const auto ref = ExifNumber(exif, "Exif.GPSInfo.GPSAltitudeRef");
      if (ref && *ref == 1) *meta.altitude = -*meta.altitude;
    }
    meta.focal_mm = ExifNumber(exif, "Exif.Photo.FocalLength");
    if (auto f35 = ExifNumber(exif, "Exif.Photo.FocalLengthIn35mmFilm");
        f35 && *f35 > 0) {
      meta.focal_35mm = f35;
    }
    // Focal plane resolution is given for the EXIF pixel dimensions; scale
    // it to the decoded image.
    const auto xres = ExifNumber(exif, "Exif.Photo.FocalPlaneXResolution");
    const auto unit = ExifNumber(exif, "Exif.Photo.FocalPlaneResolutionUnit");
    const auto exif_width = ExifNumber(exif, "Exif.Photo.PixelXDimension");
    if (xres && *xres > 0 && exif_width && *exif_width > 0) {
      const double mm_per_unit = (!unit || *unit == 2) ? 25.4
                                 : *unit == 3          ? 10.0
                                 : *unit == 4          ? 1.0
                                                       : 25.4;
      meta.focal_plane_px_per_mm =
          *xres / mm_per_unit * (meta.width / *exif_width);
    }

    meta.gimbal_ypr = XmpAngles(xmp, "Xmp.drone-dji.Gimbal");
    meta.flight_ypr = XmpAngles(xmp, "Xmp.drone-dji.Flight");
    meta.relative_altitude = XmpNumber(xmp, "Xmp.drone-dji.RelativeAltitude");
    meta.absolute_altitude = XmpNumber(xmp, "Xmp.drone-dji.AbsoluteAltitude");
    meta.readout_ms = XmpReadoutMs(xmp, path);
    if (const auto date = ExifString(exif, "Exif.Photo.DateTimeOriginal")) {
      meta.capture_time_s = ExifCaptureTime(
          *date,
          ExifString(exif, "Exif.Photo.SubSecTimeOriginal").value_or(""));
    }
  } catch (const Exiv2::AnyError& e) {
    throw InputError(path, 0, std::string("cannot read metadata: ") + e.what());
  }
  CheckRanges(meta);
  return meta;
}

std::vector<std::string> ListImageFiles(const std::string& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw InputError(folder, 0, "is not a readable folder");
  }
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file()) continue;
    const std::string ext = ToLower(entry.path().extension().string());
    if (ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".tif" ||
        ext == ".tiff") {
      names.push_back(entry.path().filename().string());
    }
  }
  if (ec) throw InputError(folder, 0, "cannot list folder: " + ec.message());
  std::sort(names.begin(), names.end());
  return names;
}

namespace {

// The focal the EXIF tags give, plausible or not.
std::optional<double> TaggedFocal(const ImageMetadata& meta) {
  if (meta.focal_mm && *meta.focal_mm > 0 && meta.focal_plane_px_per_mm) {
    return *meta.focal_mm * *meta.focal_plane_px_per_mm;
  }
  if (meta.focal_35mm) {
    return *meta.focal_35mm / 35.0 * std::max(meta.width, meta.height);
  }
  return std::nullopt;
}

// Images whose GPS gives latitude and longitude but no height take the
// median height of the others (a UAV block flies at about one height),
// with a warning; with no height in any image the block has no GNSS priors,
// and says why.
void FillMissingHeights(const std::vector<size_t>& without_height,
                        std::vector<double> heights, ExifBlock* block) {
  if (without_height.empty()) return;
  const std::string first =
      EchoText(block->pos.records[without_height[0]].image, 200);
  if (heights.empty()) {
    block->has_gps = false;
    block->no_gps_reason = fmt::format(
        "the images' GPS has latitude and longitude but no altitude (first: "
        "{}); give a POS file with heights",
        first);
    return;
  }
  const double median = Median(std::move(heights));
  for (const size_t i : without_height) {
    block->pos.records[i].position.z() = median;
  }
  WarnOnce(fmt::format(
      "{} of {} images have GPS latitude and longitude but no altitude "
      "(first: {}): they take the others' median, {:.1f} m",
      without_height.size(), block->metadata.size(), first, median));
}

// The rolling shutter's readout: the image's XMP, else the table.
void SetReadout(const ImageMetadata& meta, RigCamera* camera) {
  if (meta.readout_ms) {
    camera->readout_s = *meta.readout_ms / 1000;
    if (camera->readout_s > 0) camera->readout_source = "xmp";
  } else if (const auto table = TableReadoutS(meta.make, meta.model)) {
    camera->readout_s = *table;
    camera->readout_source = "table";
  }
}

}  // namespace

std::optional<double> KnownFocalFromExif(const ImageMetadata& meta) {
  const double max_size = std::max(meta.width, meta.height);
  const std::optional<double> focal = TaggedFocal(meta);
  // From a fisheye (0.3 the size) to a long telephoto (10): a tag far past
  // either is corrupt.
  if (focal && !(*focal >= 0.05 * max_size && *focal <= 50 * max_size)) {
    return std::nullopt;
  }
  return focal;
}

double FocalFromExif(const ImageMetadata& meta, double default_focal_factor) {
  return KnownFocalFromExif(meta).value_or(default_focal_factor *
                                           std::max(meta.width, meta.height));
}

ExifBlock ReadExifBlock(const std::string& folder,
                        const ExifBlockOptions& options) {
  options.Check();
  const std::vector<std::string> names = ListImageFiles(folder);
  if (names.empty()) throw InputError(folder, 0, "holds no images");

  ExifBlock block;
  std::vector<std::optional<ImageMetadata>> read(names.size());
  std::vector<std::string> errors(names.size());
  ParallelFor(names.size(), options.num_threads, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      try {
        if (const std::string problem = PairListNameProblem(names[i]);
            !problem.empty()) {
          throw InputError(problem);
        }
        read[i] = ReadImageMetadata((fs::path(folder) / names[i]).string(),
                                    names[i], options.image);
      } catch (const InputError& e) {
        errors[i] = e.message();
      }
    }
  });
  for (size_t i = 0; i < names.size(); ++i) {
    if (read[i]) {
      block.metadata.push_back(std::move(*read[i]));
    } else {
      const std::string path = (fs::path(folder) / names[i]).string();
      WarnOnce(SkippedImageMessage(path, errors[i]));
      block.unreadable.emplace_back(path, errors[i]);
    }
  }
  if (block.metadata.empty()) {
    throw InputError(folder, 0, "holds no readable images");
  }

  block.pos.source = folder;
  block.pos.geodetic = true;
  std::map<std::string, int> camera_of_key;
  std::vector<double> takeoff_heights, heights;
  std::vector<size_t> without_height, without_position;
  for (const ImageMetadata& meta : block.metadata) {
    // DJI writes the height above the datum in XMP as well.
    const std::optional<double> height =
        meta.altitude ? meta.altitude : meta.absolute_altitude;
    const bool gps = meta.latitude && meta.longitude && height;
    if (!(meta.latitude && meta.longitude) && options.require_gps) {
      throw InputError(meta.path, 0,
                       "has no GPS position in EXIF (give a POS file)");
    }
    if (!meta.latitude || !meta.longitude) {
      without_position.push_back(block.pos.records.size());
    } else if (!height) {
      without_height.push_back(block.pos.records.size());
    } else {
      heights.push_back(*height);
    }
    if (meta.orientation != 1) {
      WarnOnce(fmt::format(
          "{}: EXIF Orientation {} is ignored (pixels used as stored)",
          EchoText(meta.path, 300), meta.orientation));
    }
    PosRecord record;
    record.image = meta.name;
    if (meta.latitude && meta.longitude) {
      record.position = {*meta.latitude, *meta.longitude, height.value_or(0)};
    }
    if (meta.gimbal_ypr) {
      record.attitude = AttitudeKind::kCameraGimbal;
      record.angles = *meta.gimbal_ypr;
    } else if (meta.flight_ypr) {
      record.attitude = AttitudeKind::kPlatformYpr;
      record.angles = *meta.flight_ypr;
    }
    record.time_s = meta.capture_time_s;
    if (gps && meta.relative_altitude) {
      takeoff_heights.push_back(*height - *meta.relative_altitude);
    }

    if (TaggedFocal(meta) && !KnownFocalFromExif(meta)) {
      WarnOnce(fmt::format(
          "{}: the EXIF focal length gives no lens's focal for a {} x {} px "
          "image: ignored (the default, {} times its size, self-calibrated)",
          EchoText(meta.path, 300), meta.width, meta.height,
          kDefaultFocalFactor));
    }
    const double focal = FocalFromExif(meta);
    const std::string key =
        fmt::format("{} {} {}x{} f{:.3f}", meta.make, meta.model, meta.width,
                    meta.height, focal);
    auto [it, inserted] =
        camera_of_key.emplace(key, static_cast<int>(block.rig.cameras.size()));
    if (inserted) {
      RigCamera camera;
      camera.id = fmt::format(
          "{}{}{}", meta.model.empty() ? "camera" : meta.model,
          block.rig.cameras.empty() ? "" : "_",
          block.rig.cameras.empty() ? std::string()
                                    : std::to_string(block.rig.cameras.size()));
      camera.intrinsics.width = meta.width;
      camera.intrinsics.height = meta.height;
      camera.intrinsics.focal_px = focal;
      camera.intrinsics.cx = meta.width / 2.0;
      camera.intrinsics.cy = meta.height / 2.0;
      SetReadout(meta, &camera);
      block.rig.cameras.push_back(camera);
    }
    record.camera = block.rig.cameras[it->second].id;
    block.pos.records.push_back(std::move(record));
  }
  FillMissingHeights(without_height, std::move(heights), &block);
  if (!block.has_gps && options.require_gps) {
    throw InputError(block.metadata[without_height[0]].path, 0,
                     "has GPS latitude and longitude but no altitude, and no "
                     "image has one (give a POS file)");
  }
  if (!without_position.empty()) {
    block.has_gps = false;
    block.no_gps_reason = fmt::format(
        "{} of {} images have no GPS position (first: {})",
        without_position.size(), block.metadata.size(),
        EchoText(block.pos.records[without_position[0]].image, 200));
  }
  if (takeoff_heights.size() == block.metadata.size()) {
    std::nth_element(takeoff_heights.begin(),
                     takeoff_heights.begin() + takeoff_heights.size() / 2,
                     takeoff_heights.end());
    block.rig.ground_elevation = takeoff_heights[takeoff_heights.size() / 2];
  }
  return block;
}

}  // namespace obsfm
