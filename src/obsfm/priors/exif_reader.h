#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "obsfm/image/image_file.h"
#include "obsfm/priors/pos_reader.h"
#include "obsfm/priors/rig.h"

namespace obsfm {

// What an image says about itself: EXIF, DJI XMP, and its decoded size.
struct ImageMetadata {
  std::string path;
  std::string name;  // file name relative to the image folder
  int width = 0;     // decoded pixels, not EXIF tags
  int height = 0;
  std::string make, model;
  int orientation = 1;  // EXIF Orientation (1 = normal)
  std::optional<double> latitude, longitude, altitude;  // GPS, deg/m
  std::optional<double> focal_mm;
  std::optional<double> focal_35mm;
  // Pixels per mm on the focal plane, at the decoded resolution.
  std::optional<double> focal_plane_px_per_mm;
  // DJI XMP (drone-dji:*), degrees and metres.
  std::optional<Eigen::Vector3d> gimbal_ypr;
  std::optional<Eigen::Vector3d> flight_ypr;
  std::optional<double> relative_altitude;
  std::optional<double> absolute_altitude;
  // XMP Camera:LineReadoutTime (Parrot, Pix4D's camera XMP): the rolling
  // shutter's frame readout, milliseconds.
  std::optional<double> readout_ms;
  // EXIF DateTimeOriginal with SubSecTimeOriginal: seconds since
  // 1970-01-01 on the camera's clock (its time zone unknown, which capture
  // intervals do not need).
  std::optional<double> capture_time_s;
};

// Seconds since 1970-01-01 of an EXIF date "YYYY:MM:DD HH:MM:SS" and its
// sub-second digits ("" for none); nullopt for any other text or a date
// out of range (a camera without a clock writes zeros or blanks).
std::optional<double> ExifCaptureTime(const std::string& date_time,
                                      const std::string& sub_seconds);

// Reads the metadata of one image (exiv2), its size from the header
// (InspectImageFile: no pixel decoded, the pixel limit, a truncated file
// refused). Throws InputError naming the file when it is not a readable
// image.
ImageMetadata ReadImageMetadata(const std::string& path,
                                const std::string& name,
                                const ImageReadOptions& image_options = {});

// Image files (jpg, jpeg, png, tif, tiff; any case) directly in a folder,
// sorted by name. Throws InputError when the folder cannot be read.
std::vector<std::string> ListImageFiles(const std::string& folder);

// Focal length in pixels from EXIF's tags: the focal plane resolution when
// present, else the 35 mm equivalent as COLMAP does (f35 / 35 * max(width,
// height)); nullopt without them, or when they give a focal no lens has
// (outside 0.05 to 50 times the image size: a corrupt tag).
std::optional<double> KnownFocalFromExif(const ImageMetadata& meta);
// COLMAP's focal for an image without tags, times max(width, height).
inline constexpr double kDefaultFocalFactor = 1.2;
// KnownFocalFromExif, else default_focal_factor * max(width, height)
// (COLMAP's default 1.2).
double FocalFromExif(const ImageMetadata& meta,
                     double default_focal_factor = kDefaultFocalFactor);

// Priors of an image folder without a POS file.
struct ExifBlock {
  PosData pos;  // geodetic; attitude from the gimbal (else flight) angles;
                // positions (0, 0, 0) when has_gps is false
  Rig rig;      // one camera per (make, model, size, focal)
  std::vector<ImageMetadata> metadata;  // of pos.records, in order
  bool has_gps = true;                  // every image has a GPS position
  std::string no_gps_reason;            // when not: which images lack what
  // Files that could not be decoded (skipped): path and reason.
  std::vector<std::pair<std::string, std::string>> unreadable;
};

struct ExifBlockOptions {
  int num_threads = 0;
  bool require_gps = true;   // an image without GPS is an error naming it
  ImageReadOptions image{};  // the pixel limit

  void Check() const;  // throws std::invalid_argument
};

// Reads every image of a folder; files that cannot be decoded are skipped
// with a warning and listed. The ground elevation is the median of GPS
// altitude - RelativeAltitude (the take-off height) when the images carry
// DJI RelativeAltitude. The GPS height is EXIF GPSAltitude, else DJI's XMP
// AbsoluteAltitude; images with latitude and longitude but neither take the
// median height of the others (with a warning). Throws InputError when no
// image is readable.
ExifBlock ReadExifBlock(const std::string& folder,
                        const ExifBlockOptions& options = {});

}  // namespace obsfm
