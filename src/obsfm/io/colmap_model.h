#pragma once

#include <string>

#include "obsfm/scene/reconstruction.h"

namespace obsfm {

// COLMAP's text model in `folder`: cameras.txt (the camera's database
// model when it holds the camera exactly, else the simplest that does:
// ExportColmapModel; fx = fy), images.txt
// (registered images: cam_from_world quaternion w x y z, translation, camera,
// name; then every 2D point with its 3D point id or -1) and points3D.txt.
// Files are written atomically.
void WriteColmapTextModel(const Reconstruction& reconstruction,
                          const std::string& folder);

// rolling_shutter.txt beside them when a camera has a readout time (COLMAP's
// model has no place for it): per registered image of such a camera its
// readout and its velocities during it (rolling_shutter.h), and whether they
// were held at zero. Nothing is written (and an old file is removed) when no
// camera has one.
void WriteRollingShutterMotions(const Reconstruction& reconstruction,
                                const std::string& folder);

// The same model in COLMAP's binary format (cameras.bin, images.bin,
// points3D.bin; little-endian, COLMAP 3.8's layout), which COLMAP reads in
// preference to the text files.
void WriteColmapBinaryModel(const Reconstruction& reconstruction,
                            const std::string& folder);

// COLMAP 4's rigs and frames beside them (rigs.txt, frames.txt, rigs.bin,
// frames.bin), which COLMAP 4 reads with the model: one rig of the cameras
// (cam_from_rig) and a frame per exposure when the model holds each
// exposure in one rig pose (rig constraints); else each camera its own rig
// and each registered image its own frame, so that COLMAP 4 reads every
// image's pose as written.
void WriteColmapRigsAndFrames(const Reconstruction& reconstruction,
                              const std::string& folder);

// Reads a text model written by obsfm or COLMAP (models FULL_OPENCV, OPENCV,
// RADIAL, SIMPLE_RADIAL, PINHOLE, SIMPLE_PINHOLE); errors name the file and
// line.
Reconstruction ReadColmapTextModel(const std::string& folder);

// The points as a binary little-endian PLY (float x y z, uchar r g b).
void WritePointsPly(const Reconstruction& reconstruction,
                    const std::string& path);

}  // namespace obsfm
