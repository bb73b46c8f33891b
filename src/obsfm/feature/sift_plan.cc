#include "obsfm/feature/sift_plan.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "obsfm/feature/vlfeat_dense.h"
#include "sift_numerics.h"  // shaders/include: the kernels' layout

namespace obsfm {
namespace {

int OctaveSize(int image_size, int octave) {
  return octave < 0 ? image_size << -octave : image_size >> octave;
}

}  // namespace

double SiftTile::core_x0() const { return first_x ? -1e300 : cx0; }
double SiftTile::core_y0() const { return first_y ? -1e300 : cy0; }
double SiftTile::core_x1() const { return last_x ? 1e300 : cx1; }
double SiftTile::core_y1() const { return last_y ? 1e300 : cy1; }

double SiftOctave::scale() const { return std::pow(2.0, octave); }

bool SiftUsesTiles(int width, int height,
                   const SiftExtractionOptions& options) {
  const int first_width = OctaveSize(width, options.first_octave);
  const int first_height = OctaveSize(height, options.first_octave);
  const int one_tile = options.tile_size + 2 * SiftTileMargin(options);
  return options.tile_size > 0 && options.first_octave >= -1 &&
         options.first_octave <= 0 &&
         std::max(first_width, first_height) > one_tile;
}

std::vector<SiftOctave> PlanSiftOctaves(int width, int height,
                                        const SiftExtractionOptions& options,
                                        bool tiled) {
  const int margin = SiftTileMargin(options);
  std::vector<SiftOctave> octaves;
  for (int i = 0; i < options.num_octaves; ++i) {
    SiftOctave o;
    o.octave = options.first_octave + i;
    o.width = OctaveSize(width, o.octave);
    o.height = OctaveSize(height, o.octave);
    if (o.width < 1 || o.height < 1) break;
    o.last = i + 1 == options.num_octaves;
    const int tile = tiled ? options.tile_size : std::max(o.width, o.height);
    for (int cy0 = 0; cy0 < o.height; cy0 += tile) {
      for (int cx0 = 0; cx0 < o.width; cx0 += tile) {
        SiftTile t;
        t.cx0 = cx0;
        t.cy0 = cy0;
        t.cx1 = std::min(o.width, cx0 + tile);
        t.cy1 = std::min(o.height, cy0 + tile);
        t.rx0 = tiled ? std::max(0, cx0 - margin) : 0;
        t.ry0 = tiled ? std::max(0, cy0 - margin) : 0;
        t.rx1 = tiled ? std::min(o.width, t.cx1 + margin) : o.width;
        t.ry1 = tiled ? std::min(o.height, t.cy1 + margin) : o.height;
        t.first_x = cx0 == 0;
        t.first_y = cy0 == 0;
        t.last_x = t.cx1 == o.width;
        t.last_y = t.cy1 == o.height;
        o.tiles.push_back(t);
      }
    }
    octaves.push_back(std::move(o));
  }
  return octaves;
}

double SiftSigma0(const SiftExtractionOptions& options) {
  return 1.6 * std::pow(2.0, 1.0 / options.octave_resolution);
}

SiftBlurs SiftOctaveBlurs(const SiftExtractionOptions& options,
                          bool first_octave) {
  // vl_sift_new / vl_sift_process_first_octave: s_min = -1, s_max = S + 1.
  const int S = options.octave_resolution;
  const double sigmak = std::pow(2.0, 1.0 / S);
  const double sigma0 = 1.6 * sigmak;
  const double dsigma0 = sigma0 * std::sqrt(1.0 - 1.0 / (sigmak * sigmak));
  SiftBlurs blurs;
  if (first_octave) {
    const double sa = sigma0 * std::pow(sigmak, -1);
    const double sb = 0.5 * std::pow(2.0, -options.first_octave);
    if (sa > sb) blurs.base = std::sqrt(sa * sa - sb * sb);
  }
  for (int s = 0; s <= S + 1; ++s) {
    blurs.levels.push_back(dsigma0 * std::pow(sigmak, s));
  }
  return blurs;
}

std::vector<float> SiftPixelTable() {
  std::vector<float> table(256);
  const float scale = static_cast<float>(1.0 / 255.0);
  for (int v = 0; v < 256; ++v) table[v] = static_cast<float>(v) * scale;
  return table;
}

void SiftFeatureCollector::AddOctave(std::vector<SiftDetection>* detections) {
  std::stable_sort(detections->begin(), detections->end(),
                   [](const SiftDetection& a, const SiftDetection& b) {
                     return std::tie(a.level, a.iy, a.ix) <
                            std::tie(b.level, b.iy, b.ix);
                   });
  int previous = INT32_MIN;
  for (SiftDetection& d : *detections) {
    if (d.level != previous) {
      levels_.emplace_back();
      previous = d.level;
    }
    Level& level = levels_.back();
    ++level.detected;
    for (size_t o = 0; o < d.keypoints.size(); ++o) {
      level.keypoints.push_back(d.keypoints[o]);
      level.descriptors.push_back(d.descriptors[o]);
    }
  }
  detections->clear();
}

void SiftFeatureCollector::Finish(int max_num_features,
                                  FeatureKeypoints* keypoints,
                                  FeatureDescriptors* descriptors) {
  // Whole levels from the coarsest down until max_num_features is passed
  // (COLMAP's rule: the limit counts detections, not orientations).
  size_t first_kept = 0;
  int total = 0;
  for (size_t i = levels_.size(); i-- > 0;) {
    total += levels_[i].detected;
    if (total > max_num_features) {
      first_kept = i;
      break;
    }
  }
  size_t kept = 0;
  for (size_t i = first_kept; i < levels_.size(); ++i) {
    kept += levels_[i].keypoints.size();
  }
  keypoints->clear();
  keypoints->reserve(kept);
  descriptors->resize(kept, 128);
  size_t row = 0;
  for (size_t i = first_kept; i < levels_.size(); ++i) {
    for (size_t k = 0; k < levels_[i].keypoints.size(); ++k) {
      keypoints->push_back(levels_[i].keypoints[k]);
      descriptors->row(row++) = levels_[i].descriptors[k];
    }
  }
  levels_.clear();
}

int SiftFinestKeptLevel(size_t coarser, const SiftLevelCounts& counts,
                        int max_num_features) {
  const size_t budget = static_cast<size_t>(max_num_features);
  int finest = INT_MAX;
  for (auto it = counts.rbegin(); it != counts.rend(); ++it) {
    if (coarser > budget) break;
    finest = it->first;
    coarser += it->second;
  }
  return coarser > budget ? finest : INT_MIN;
}

size_t SiftDetectionsIn(const SiftLevelCounts& counts, SiftLevelRange range) {
  size_t n = 0;
  for (const auto& [level, count] : counts)
    n += range.Contains(level) ? count : 0;
  return n;
}

SiftLevelRange SiftMissedLevels(const SiftLevelCounts& counts, int kept,
                                int from) {
  const SiftLevelRange missed{kept, from};
  return SiftDetectionsIn(counts, missed) > 0 ? missed : SiftLevelRange{0, 0};
}

SiftBudgetCut DetectSiftOctavesCoarsestFirst(
    int num_octaves, int max_num_features, SiftBudgetCut guess,
    const SiftOctaveDetection& detect) {
  size_t detected = 0;
  for (int o = num_octaves - 1; o >= 0; --o) {
    const int from = o == guess.octave ? guess.level : INT_MIN;
    const SiftLevelCounts counts = detect(o, detected, from);
    const int kept = SiftFinestKeptLevel(detected, counts, max_num_features);
    detected += SiftDetectionsIn(counts, {});
    if (detected > static_cast<size_t>(max_num_features)) return {o, kept};
  }
  return {0, INT_MIN};
}

SiftLevelChoice SiftFixedLevels(SiftLevelRange levels) {
  return [levels](const SiftLevelCounts&) { return levels; };
}

SiftLevelCounts DescribeSiftOctave(size_t num_tiles, size_t coarser, int from,
                                   int max_num_features,
                                   const SiftTilesPass& pass) {
  SiftLevelCounts counts;
  if (num_tiles == 1) {
    pass(
        [&](const SiftLevelCounts& tile) {
          return SiftLevelRange{
              SiftFinestKeptLevel(coarser, tile, max_num_features)};
        },
        &counts);
    return counts;
  }
  pass(SiftFixedLevels({from}), &counts);
  const int kept = SiftFinestKeptLevel(coarser, counts, max_num_features);
  const SiftLevelRange missed = SiftMissedLevels(counts, kept, from);
  if (!missed.empty()) pass(SiftFixedLevels(missed), nullptr);
  return counts;
}

SiftDescriptorBytes QuantizeVlfeatDescriptor(const float* vlfeat,
                                             bool root_sift) {
  SiftDescriptorBytes bytes;
  QuantizeDescriptor(vlfeat, root_sift, bytes.data());
  return bytes;
}

SiftDescriptorBytes UnpackSiftDescriptor(const uint32_t* words) {
  SiftDescriptorBytes bytes;
  for (int k = 0; k < OBSFM_SIFT_DESCRIPTOR_SIZE; ++k) {
    bytes[k] = static_cast<uint8_t>(words[k / 4] >> (8 * (k % 4)));
  }
  return bytes;
}

}  // namespace obsfm
