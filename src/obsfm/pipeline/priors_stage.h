#pragma once

#include <optional>
#include <string>

#include "obsfm/priors/exif_reader.h"
#include "obsfm/priors/image_priors.h"

namespace obsfm {

// Where the priors of a run come from. Any of:
//  - pos + rig: the flight log and the rig file;
//  - pos + images: cameras from the images' EXIF;
//  - images alone: positions and attitude from EXIF/DJI XMP.
struct PriorsInput {
  std::string pos_path;
  std::string rig_path;
  std::string image_folder;
  PriorOptions options;

  // Throws InputError when the combination cannot work.
  void Check() const;
};

// Stage 1 of every pipeline: reads and checks all inputs, then computes the
// camera poses and footprints. Reads everything before anything is written,
// so bad input leaves no output behind.
PriorBlock LoadPriors(const PriorsInput& input);

// Priors from images already read (positions and attitude from EXIF/XMP);
// the rig file of `input`, when given, replaces the EXIF cameras.
PriorBlock PriorsFromExif(const ExifBlock& exif, const PriorsInput& input);

// A rig file's camera size must be its images' (as stored): with another,
// every focal length, footprint and distortion is wrong and nothing orients.
// The first readable image of each camera (name, rig camera index) is
// checked from its header; a mismatch is an InputError naming the rig file,
// the camera and the image. Later images that disagree are the extract
// stage's to skip one by one.
void CheckRigImageSizes(const Rig& rig,
                        const std::vector<std::pair<std::string, int>>& images,
                        const PriorsInput& input);

// One line per image: name, camera, exposure, centre, viewing direction,
// footprint centre, area, flags, and the polygon as WKT.
std::string FootprintsToCsv(const PriorBlock& block);

}  // namespace obsfm
