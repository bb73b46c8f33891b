#pragma once

#include <Eigen/Core>
#include <climits>
#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "obsfm/feature/sift.h"
#include "obsfm/scene/features.h"

namespace obsfm {

// What every SIFT backend shares so that they find the same features: the
// octaves and tiles of the scale space, VLFeat's blur kernels, and COLMAP's
// order and feature budget over the detections.

// One tile of an octave, in octave pixels: the region whose scale space is
// built, and the core whose keypoints it keeps (tiles' cores partition the
// octave; the region adds SiftTileMargin around it).
struct SiftTile {
  int rx0 = 0, ry0 = 0, rx1 = 0, ry1 = 0;  // region [rx0, rx1) x [ry0, ry1)
  int cx0 = 0, cy0 = 0, cx1 = 0, cy1 = 0;  // core
  // Core bounds as keypoint tests use them: open at the octave's borders.
  double core_x0() const;
  double core_y0() const;
  double core_x1() const;
  double core_y1() const;
  bool first_x = false, first_y = false, last_x = false, last_y = false;
};

struct SiftOctave {
  int octave = 0;  // VLFeat's o: -1 upsampled, 0 input pixels, ...
  int width = 0, height = 0;
  bool last = false;  // no next octave to build
  std::vector<SiftTile> tiles;
  double scale() const;  // image pixels per octave pixel
};

// The octaves of an image of width x height, each in tiles of
// options.tile_size (one tile when `tiled` is false).
std::vector<SiftOctave> PlanSiftOctaves(int width, int height,
                                        const SiftExtractionOptions& options,
                                        bool tiled);

// Whether the CPU path tiles this image (octaves larger than one tile).
bool SiftUsesTiles(int width, int height, const SiftExtractionOptions& options);

// The blurs of an octave (each with GaussianKernel, compute/image_ops.h): the
// first octave's base (0 if none) and levels s = s_min + 1 .. s_max, each from
// the one before.
struct SiftBlurs {
  double base = 0;
  std::vector<double> levels;
};
SiftBlurs SiftOctaveBlurs(const SiftExtractionOptions& options,
                          bool first_octave);

// VLFeat's sigma0 (1.6 * 2^(1/S)).
double SiftSigma0(const SiftExtractionOptions& options);

// The table converting 8-bit pixels to floats, as the CPU path converts
// (OpenCV's v * (1/255.f)).
std::vector<float> SiftPixelTable();

using SiftDescriptorBytes = Eigen::Matrix<uint8_t, 1, 128>;

// A keypoint found at DoG level `level` of an octave, at octave pixel
// (ix, iy) after refinement, with one feature a kept orientation.
struct SiftDetection {
  int level = 0;
  int iy = 0, ix = 0;
  FeatureKeypoints keypoints;
  std::vector<SiftDescriptorBytes> descriptors;
};

// Collects detections octave by octave and applies COLMAP's rule: whole
// DoG levels from the coarsest down until max_num_features detections
// (before orientations) are passed.
class SiftFeatureCollector {
 public:
  // One octave's detections, any order (sorted here by level, then VLFeat's
  // scan order, stable).
  void AddOctave(std::vector<SiftDetection>* detections);
  void Finish(int max_num_features, FeatureKeypoints* keypoints,
              FeatureDescriptors* descriptors);

 private:
  struct Level {
    int detected = 0;
    FeatureKeypoints keypoints;
    std::vector<SiftDescriptorBytes> descriptors;
  };
  std::vector<Level> levels_;
};

// Counts of detections a DoG level (VLFeat's `is`) of one octave.
using SiftLevelCounts = std::map<int, size_t>;

// The finest level of an octave that SiftFeatureCollector::Finish keeps,
// given `coarser` detections in the coarser octaves and the octave's own
// counts: a level is kept while the detections coarser than it do not pass
// the budget. INT_MIN where the octave does not pass it (all kept).
int SiftFinestKeptLevel(size_t coarser, const SiftLevelCounts& counts,
                        int max_num_features);

// DoG levels [from, to) of an octave.
struct SiftLevelRange {
  int from = INT_MIN, to = INT_MAX;
  bool Contains(int level) const { return level >= from && level < to; }
  bool empty() const { return from >= to; }
};

// The detections `counts` holds at the levels `range`.
size_t SiftDetectionsIn(const SiftLevelCounts& counts, SiftLevelRange range);

// Where an image's detections passed the feature budget: the octave (an
// index into PlanSiftOctaves' plan; 0, the finest, where none did; -1 not
// known) and its finest level kept. Backends guess an image's from the
// last image of its size, to describe only the levels the budget keeps.
struct SiftBudgetCut {
  int octave = -1;
  int level = INT_MIN;
};

// The levels an octave described from `from` on still owes: those from
// `kept` (the finest the budget keeps) up to `from`; empty where they hold
// no detection.
SiftLevelRange SiftMissedLevels(const SiftLevelCounts& counts, int kept,
                                int from);

// A backend's detection of octave `octave` (an index into PlanSiftOctaves'
// plan) given `coarser` detections in the octaves coarser than it: its
// levels described from `from` on (the guess's level in the guessed
// octave, INT_MIN in the others) or from the level its counts keep, and its
// counts returned.
using SiftOctaveDetection =
    std::function<SiftLevelCounts(int octave, size_t coarser, int from)>;

// Coarsest-first detection as every backend drives it: the octaves of
// `num_octaves` from the coarsest down, each by `detect`, until their
// detections pass `max_num_features`. Returns where they passed, the guess
// for the next image of the size ({0, INT_MIN} where they never did).
SiftBudgetCut DetectSiftOctavesCoarsestFirst(int num_octaves,
                                             int max_num_features,
                                             SiftBudgetCut guess,
                                             const SiftOctaveDetection& detect);

// Which DoG levels of a tile get orientations and descriptors, chosen from
// the counts of the tile's core once it is detected.
using SiftLevelChoice =
    std::function<SiftLevelRange(const SiftLevelCounts& tile)>;

// The same levels whatever the counts.
SiftLevelChoice SiftFixedLevels(SiftLevelRange levels);

// One pass over an octave's tiles: each built and detected, its core's
// detections counted into `counts` where it is not null, and its keypoints
// at the levels `levels` chooses given orientations and descriptors.
using SiftTilesPass =
    std::function<void(const SiftLevelChoice& levels, SiftLevelCounts* counts)>;

// Octave detection as every backend does it, `coarser` detections before
// the octave. In one tile its counts are known before any keypoint is
// described: one pass, described from the level they keep. In several,
// counts are known only once every tile is detected: described from
// `from` (the guess) on in the pass that counts, then, where the budget
// keeps finer levels that hold detections, those in a second pass, the
// tiles built again. A wrong guess costs a pass, never a feature. Returns
// the octave's counts.
SiftLevelCounts DescribeSiftOctave(size_t num_tiles, size_t coarser, int from,
                                   int max_num_features,
                                   const SiftTilesPass& pass);

// COLMAP's bytes of a VLFeat float descriptor, in UBC order
// (shaders/include/sift_numerics.h: the GPU kernels' own quantiser).
SiftDescriptorBytes QuantizeVlfeatDescriptor(const float* vlfeat,
                                             bool root_sift);

// The bytes of a descriptor packed as the quantiser packs them (32 words,
// byte k in bits 8 (k % 4) of word k / 4).
SiftDescriptorBytes UnpackSiftDescriptor(const uint32_t* words);

}  // namespace obsfm
