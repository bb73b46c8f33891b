#pragma once

#include <optional>
#include <string>
#include <vector>

#include "obsfm/geometry/geodetic.h"
#include "obsfm/geometry/polygon.h"
#include "obsfm/image/image_file.h"
#include "obsfm/priors/camera_pose.h"
#include "obsfm/priors/footprint.h"
#include "obsfm/priors/pos_reader.h"
#include "obsfm/priors/rig.h"

namespace obsfm {

struct PriorOptions {
  // Ground elevation in the frame of the POS positions; overrides the rig's.
  std::optional<double> ground_elevation;
  // Used only when nothing tells the ground elevation (no option, no rig
  // value, no DJI RelativeAltitude): ground = median camera height minus
  // this, with a warning.
  double assumed_flight_height = 100.0;
  // Positions closer than this (metres) in consecutive rows are one exposure
  // of a multi-camera rig.
  double exposure_merge_distance = 1e-3;
  FootprintOptions footprint;
  int num_threads = 0;  // 0: all cores
  // With an image folder: POS records whose image is not in it are dropped
  // with a warning naming the line (else they are an InputError).
  bool skip_missing_images = false;
  // How the images are read (the pixel limit), here and by `extract`.
  ImageReadOptions image{};

  void Check() const;  // throws std::invalid_argument
};

// Everything the priors say about one image.
struct ImagePrior {
  std::string name;
  int line = 0;      // POS file line (0 from EXIF)
  int camera = 0;    // index into the rig's cameras
  int exposure = 0;  // images of one rig exposure share it
  Eigen::Vector3d gnss_position = Eigen::Vector3d::Zero();  // ENU
  Eigen::Matrix3d world_from_platform = Eigen::Matrix3d::Identity();
  CameraPose pose;  // camera pose in ENU (Eq. 1)
  std::optional<double> sigma_xy, sigma_z;
  std::optional<double> time_s;  // capture time (PosRecord::time_s)
  Footprint footprint;
};

struct PriorBlock {
  Rig rig;
  std::optional<LocalEnuFrame> enu;  // set when the POS data is geodetic
  double ground_z = 0.0;             // ground plane in ENU
  std::string ground_source;         // "option", "rig", "exif" or "assumed"
  std::vector<ImagePrior> images;
  // POS records dropped by skip_missing_images: (line, image).
  std::vector<std::pair<int, std::string>> missing_images;
  // Images left out because their GNSS position lies more than
  // kMaxKmFromBlock from the block's median (a receiver without a fix
  // writes 0, 0; a flipped latitude or longitude reference): the warning.
  std::vector<std::string> far_images;

  // Union of the envelopes of all valid footprints.
  Box2 FootprintExtent() const;
  int NumExposures() const;
  int NumInvalidFootprints() const;
};

inline constexpr double kMaxKmFromBlock = 50;

// Checks the records against the rig (and the image folder when given),
// converts positions to a local ENU frame around the block centre, computes
// every camera pose (Eq. 1) and footprint. Bad input is an InputError naming
// the POS file and line. `ground_from_exif`: estimate from EXIF, if any.
PriorBlock BuildPriorBlock(const PosData& pos, const Rig& rig,
                           const PriorOptions& options,
                           const std::string& image_folder = "",
                           std::optional<double> ground_from_exif = {});

// Headings (degrees) of exposures from the flight direction: for each
// exposure the segment to a neighbour whose length is closest to the median
// spacing (so the jump between strips is not taken for the direction);
// both neighbours are averaged when their directions agree within 30 deg.
std::vector<double> HeadingsFromTrack(
    const std::vector<Eigen::Vector3d>& exposure_positions);

}  // namespace obsfm
