#include "obsfm/feature/sift.h"

#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <tuple>

#include "obsfm/feature/sift_plan.h"
#include "obsfm/feature/vlfeat_dense.h"

extern "C" {
#include <vl/sift.h>
}

namespace obsfm {
namespace {

using VlSiftPtr = std::unique_ptr<VlSiftFilt, void (*)(VlSiftFilt*)>;

VlSiftPtr NewVlSift(int width, int height, int num_octaves, int first_octave,
                    const SiftExtractionOptions& options) {
  VlSiftPtr sift(vl_sift_new(width, height, num_octaves,
                             options.octave_resolution, first_octave),
                 &vl_sift_delete);
  if (!sift) throw std::bad_alloc();
  vl_sift_set_peak_thresh(sift.get(), options.peak_threshold);
  vl_sift_set_edge_thresh(sift.get(), options.edge_threshold);
  return sift;
}

// The first octave's levels up to `last_level` (VLFeat's own loops build
// them all).
int FirstOctave(VlSiftFilt* sift, const float* image,
                const SiftExtractionOptions& options,
                int last_level = INT_MAX) {
  return options.vectorized ? ProcessFirstOctave(sift, image, last_level)
                            : vl_sift_process_first_octave(sift, image);
}

int NextOctave(VlSiftFilt* sift, const SiftExtractionOptions& options) {
  return options.vectorized ? ProcessNextOctave(sift)
                            : vl_sift_process_next_octave(sift);
}

// Where a tile's keypoints go: tile octave pixels -> image pixels.
struct TileFrame {
  double octave_x0 = 0, octave_y0 = 0;  // tile origin in octave pixels
  double octave_scale = 1;              // image pixels per octave pixel
  // Core in octave pixels: keypoints outside it belong to other tiles.
  double core_x0 = -1e300, core_y0 = -1e300, core_x1 = 1e300, core_y1 = 1e300;
};

void DetectKeypoints(VlSiftFilt* sift, const SiftExtractionOptions& options) {
  if (options.vectorized) {
    Detect(sift);
  } else {
    vl_sift_detect(sift);
  }
}

bool InCore(const VlSiftKeypoint& k, double xper, const TileFrame& frame) {
  const double u = k.x / xper + frame.octave_x0;
  const double v = k.y / xper + frame.octave_y0;
  return u >= frame.core_x0 && u < frame.core_x1 && v >= frame.core_y0 &&
         v < frame.core_y1;
}

// Detections a DoG level (VLFeat's `is`) in the core of the octave just
// detected in `sift`, added to *counts.
void CountCore(const VlSiftFilt* sift, const TileFrame& frame,
               SiftLevelCounts* counts) {
  const VlSiftKeypoint* detected = vl_sift_get_keypoints(sift);
  const double xper = std::pow(2.0, vl_sift_get_octave_index(sift));
  for (int i = 0; i < vl_sift_get_nkeypoints(sift); ++i) {
    if (InCore(detected[i], xper, frame)) ++(*counts)[detected[i].is];
  }
}

// Appends what lies in the core of the octave VLFeat has just built and
// detected, at the DoG levels `levels`, with orientations and descriptors,
// in VLFeat's order.
void CollectOctave(VlSiftFilt* sift, const TileFrame& frame,
                   const SiftExtractionOptions& options, SiftLevelRange levels,
                   std::vector<SiftDetection>* out) {
  const VlSiftKeypoint* detected = vl_sift_get_keypoints(sift);
  const int count = vl_sift_get_nkeypoints(sift);
  const double xper = std::pow(2.0, vl_sift_get_octave_index(sift));
  // Keypoints and orientations first, then every descriptor at once.
  std::vector<const VlSiftKeypoint*> described;
  std::vector<double> described_angles;
  const size_t first = out->size();
  for (int i = 0; i < count; ++i) {
    const VlSiftKeypoint& k = detected[i];
    if (!levels.Contains(k.is) || !InCore(k, xper, frame)) continue;
    const double u = k.x / xper + frame.octave_x0;
    const double v = k.y / xper + frame.octave_y0;
    SiftDetection d;
    d.level = k.is;
    d.ix = k.ix + static_cast<int>(frame.octave_x0);
    d.iy = k.iy + static_cast<int>(frame.octave_y0);
    double angles[4] = {0, 0, 0, 0};
    const int orientations =
        options.upright ? 1
        : options.vectorized
            ? CalcKeypointOrientations(sift, angles, &k)
            : vl_sift_calc_keypoint_orientations(sift, angles, &k);
    const float x = static_cast<float>(u * frame.octave_scale);
    const float y = static_cast<float>(v * frame.octave_scale);
    const float sigma = static_cast<float>(k.sigma / xper * frame.octave_scale);
    for (int o = 0; o < std::min(orientations, options.max_num_orientations);
         ++o) {
      // VLFeat puts pixel centres at integers; COLMAP at +0.5.
      d.keypoints.push_back(FeatureKeypoint::FromScaleOrientation(
          x + 0.5f, y + 0.5f, sigma, static_cast<float>(angles[o])));
      described.push_back(&k);
      described_angles.push_back(angles[o]);
    }
    out->push_back(std::move(d));
  }
  // VLFeat leaves the descriptor untouched for keypoints on the last row or
  // column (COLMAP then stores whatever memory held): zeros.
  std::vector<float> raw(128 * described.size(), 0.0f);
  std::vector<float*> slots(described.size());
  for (size_t j = 0; j < described.size(); ++j) slots[j] = &raw[128 * j];
  if (options.vectorized) {
    CalcKeypointDescriptors(sift, static_cast<int>(described.size()),
                            described.data(), described_angles.data(),
                            slots.data());
  } else {
    for (size_t j = 0; j < described.size(); ++j) {
      vl_sift_calc_keypoint_descriptor(sift, slots[j], described[j],
                                       described_angles[j]);
    }
  }
  size_t j = 0;
  for (size_t i = first; i < out->size(); ++i) {
    SiftDetection& d = (*out)[i];
    for (size_t o = 0; o < d.keypoints.size(); ++o) {
      d.descriptors.push_back(
          QuantizeVlfeatDescriptor(slots[j++], options.root_sift));
    }
  }
}

// The whole scale space at once, as COLMAP runs VLFeat.
void DetectWhole(const cv::Mat& image, const SiftExtractionOptions& options,
                 SiftFeatureCollector* collector) {
  VlSiftPtr sift = NewVlSift(image.cols, image.rows, options.num_octaves,
                             options.first_octave, options);
  std::vector<SiftDetection> detections;
  bool first = true;
  while (true) {
    const int status =
        first ? FirstOctave(sift.get(), image.ptr<float>(), options)
              : NextOctave(sift.get(), options);
    first = false;
    if (status != VL_ERR_OK) break;
    TileFrame frame;
    frame.octave_scale = std::pow(2.0, vl_sift_get_octave_index(sift.get()));
    DetectKeypoints(sift.get(), options);
    CollectOctave(sift.get(), frame, options, {}, &detections);
    collector->AddOctave(&detections);
  }
}

}  // namespace

int SiftTileMargin(const SiftExtractionOptions& options) {
  // VLFeat's scale space: sigma0 = 1.6 * 2^(1/S) at level 0, levels s_min=-1
  // .. s_max=S+1, each blurred from the one before with a kernel of radius
  // ceil(4 sd); keypoints at levels 1 .. S-1 refined by up to 5 pixels and
  // 1.5 levels.
  const int S = options.octave_resolution;
  const double k = std::pow(2.0, 1.0 / S), sigma0 = 1.6 * k;
  const double dsigma0 = sigma0 * std::sqrt(1.0 - 1.0 / (k * k));
  auto radius = [](double sd) { return std::max(1.0, std::ceil(4.0 * sd)); };
  // First-octave base blur, from 0.5 (x2 when upsampled) up to 1.6.
  const double base = std::sqrt(std::max(0.0, 1.6 * 1.6 - 1.0));
  std::vector<double> support = {radius(base)};  // support[s + 1]
  for (int s = 0; s <= S + 1; ++s) {
    support.push_back(support.back() + radius(dsigma0 * std::pow(k, s)));
  }
  const double dog_reach = support.back() + 5 + 2;
  // Descriptor window (VLFeat: magnif 3, 4x4 cells, rotated) at the largest
  // refined scale, on the gradients of level S-2's neighbour S-1.
  const double sigma_max = sigma0 * std::pow(2.0, (S - 1 + 1.5) / S);
  const double window =
      std::floor(std::sqrt(2.0) * 3.0 * sigma_max * 2.5 + 0.5);
  const double descriptor_reach = support[S] + 1 + window + 5 + 2;
  const int margin =
      static_cast<int>(std::ceil(std::max(dog_reach, descriptor_reach)));
  return margin + (margin & 1);  // even: tiles stay aligned to 2x2 blocks
}

namespace {

// One VLFeat filter a thread for the tiles of every image it extracts, as
// large as the largest tile so far: fresh buffers for each tile would
// fault in every page of its scale space again (VLFeat's buffers scale
// with the octave's pixels, whatever the first octave).
// Asks the kernel for huge pages in a buffer not yet touched, so that
// faulting in a scale space of some 100 MB takes tens of faults, not tens of
// thousands (a hint: where transparent huge pages are off, nothing changes).
void AdviseHugePages(void* buffer, size_t bytes) {
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  const uintptr_t begin =
      (reinterpret_cast<uintptr_t>(buffer) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end =
      (reinterpret_cast<uintptr_t>(buffer) + bytes) & ~(kHuge - 1);
  if (end > begin) {
    madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
  }
}

class TileFilter {
 public:
  // The filter for a tile of width x height input pixels, in the state
  // vl_sift_new(width, height, 1, S, first_octave) leaves it.
  VlSiftFilt* For(int width, int height, int first_octave,
                  const SiftExtractionOptions& options) {
    const int64_t pixels =
        (static_cast<int64_t>(width) << -std::min(first_octave, 0)) *
        (static_cast<int64_t>(height) << -std::min(first_octave, 0));
    if (!filter_ || pixels > capacity_ ||
        filter_->S != options.octave_resolution) {
      filter_ = NewVlSift(width, height, 1, first_octave, options);
      capacity_ = pixels;
      const size_t floats = static_cast<size_t>(pixels) * sizeof(float);
      const VlSiftFilt* f = filter_.get();
      AdviseHugePages(f->octave, floats * (f->s_max - f->s_min + 1));
      AdviseHugePages(f->dog, floats * (f->s_max - f->s_min));
      AdviseHugePages(f->grad, 2 * floats * (f->s_max - f->s_min));
      AdviseHugePages(f->temp, floats);
    }
    VlSiftFilt* f = filter_.get();
    f->width = width;
    f->height = height;
    f->o_min = f->o_cur = first_octave;
    f->sigman = 0.5;
    f->grad_o = first_octave - 1;
    vl_sift_set_peak_thresh(f, options.peak_threshold);
    vl_sift_set_edge_thresh(f, options.edge_threshold);
    return f;
  }

 private:
  VlSiftPtr filter_{nullptr, &vl_sift_delete};
  int64_t capacity_ = 0;
};

// The scale space of tile t of `octave` in `filter`, from the image (the
// first octave) or the octave's stitched base, up to Gaussian level
// `last_level`; nullptr where VLFeat has no octave to build.
VlSiftFilt* BuildTile(const cv::Mat& image, const cv::Mat& base,
                      const SiftOctave& octave, const SiftTile& t,
                      const SiftExtractionOptions& options, int last_level,
                      TileFilter* filter) {
  VlSiftFilt* sift = nullptr;
  cv::Mat pixels;
  if (base.empty() && octave.octave == -1) {
    // Input pixels; VLFeat upsamples the tile.
    const cv::Rect input(t.rx0 / 2, t.ry0 / 2, (t.rx1 + 1) / 2 - t.rx0 / 2,
                         (t.ry1 + 1) / 2 - t.ry0 / 2);
    pixels = image(input).clone();
    sift = filter->For(input.width, input.height, -1, options);
  } else {
    const cv::Mat& source = base.empty() ? image : base;
    pixels =
        source(cv::Rect(t.rx0, t.ry0, t.rx1 - t.rx0, t.ry1 - t.ry0)).clone();
    sift = filter->For(pixels.cols, pixels.rows, 0, options);
    // The base is already blurred to level s_min: no blur on top.
    if (!base.empty()) {
      sift->sigman = sift->sigma0 * std::pow(sift->sigmak, sift->s_min);
    }
  }
  return FirstOctave(sift, pixels.ptr<float>(), options, last_level) ==
                 VL_ERR_OK
             ? sift
             : nullptr;
}

// The tile's core of level s_best sampled at even pixels into the next
// octave's base (VLFeat's copy_and_downsample).
void StitchNextBase(const VlSiftFilt* sift, const SiftTile& t, int s_best,
                    cv::Mat* next) {
  const float* level = vl_sift_get_octave(sift, s_best);
  const int stride = vl_sift_get_octave_width(sift);
  for (int y = t.cy0 / 2; y < std::min(next->rows, (t.cy1 + 1) / 2); ++y) {
    float* row = next->ptr<float>(y);
    const float* in = level + static_cast<size_t>(2 * y - t.ry0) * stride;
    for (int x = t.cx0 / 2; x < std::min(next->cols, (t.cx1 + 1) / 2); ++x) {
      row[x] = in[2 * x - t.rx0];
    }
  }
}

TileFrame FrameOf(const SiftOctave& octave, const SiftTile& t) {
  TileFrame frame;
  frame.octave_x0 = t.rx0;
  frame.octave_y0 = t.ry0;
  frame.octave_scale = octave.scale();
  frame.core_x0 = t.core_x0();
  frame.core_y0 = t.core_y0();
  frame.core_x1 = t.core_x1();
  frame.core_y1 = t.core_y1();
  return frame;
}

// One octave's detection: its tiles built (from `base`, empty for the
// first octave), detected and counted a level, with orientations and
// descriptors for the levels `levels` chooses from each tile's counts;
// level s_best stitched into `next` where given.
void CollectTiles(const cv::Mat& image, const cv::Mat& base,
                  const SiftOctave& octave, const SiftLevelChoice& levels,
                  const SiftExtractionOptions& options, TileFilter* filter,
                  std::vector<SiftDetection>* out, SiftLevelCounts* counts,
                  cv::Mat* next = nullptr) {
  for (const SiftTile& t : octave.tiles) {
    VlSiftFilt* sift =
        BuildTile(image, base, octave, t, options, INT_MAX, filter);
    if (!sift) continue;
    if (next) StitchNextBase(sift, t, options.octave_resolution - 1, next);
    DetectKeypoints(sift, options);
    const TileFrame frame = FrameOf(octave, t);
    SiftLevelCounts tile;
    CountCore(sift, frame, &tile);
    if (counts) {
      for (const auto& [level, n] : tile) (*counts)[level] += n;
    }
    CollectOctave(sift, frame, options, levels(tile), out);
  }
}

// First every octave's base, finest first (each tile blurred up to the level
// the next base samples), then detection from the coarsest octave down,
// stopping after the octave that passes the budget (DescribeSiftOctave).
SiftBudgetCut DetectCoarsestFirst(
    const cv::Mat& image, const std::vector<SiftOctave>& octaves,
    const SiftExtractionOptions& options, SiftBudgetCut guess,
    TileFilter* filter, std::vector<std::vector<SiftDetection>>* detections) {
  const int s_best = options.octave_resolution - 1;  // min(s_min + S, s_max)
  const int n = static_cast<int>(octaves.size());
  std::vector<cv::Mat> bases(n);  // level s_min; empty for the first octave
  for (int o = 0; o + 1 < n; ++o) {
    const SiftOctave& octave = octaves[o];
    bases[o + 1].create(octave.height >> 1, octave.width >> 1, CV_32F);
    for (const SiftTile& t : octave.tiles) {
      const VlSiftFilt* sift =
          BuildTile(image, bases[o], octave, t, options, s_best, filter);
      if (sift) StitchNextBase(sift, t, s_best, &bases[o + 1]);
    }
  }
  return DetectSiftOctavesCoarsestFirst(
      n, options.max_num_features, guess, [&](int o, size_t coarser, int from) {
        return DescribeSiftOctave(
            octaves[o].tiles.size(), coarser, from, options.max_num_features,
            [&](const SiftLevelChoice& levels, SiftLevelCounts* counts) {
              CollectTiles(image, bases[o], octaves[o], levels, options, filter,
                           &(*detections)[o], counts);
            });
      });
}

// The same features in one pass, finest octave first: each tile is built
// once, its level s_best stitched into the next base and its keypoints
// detected, the finest octave's described from the guess's level on; then
// the octaves that coarsest-first detection would not have reached are
// dropped. Faster where the finest octave is needed, slower where it is not.
SiftBudgetCut DetectFinestFirst(
    const cv::Mat& image, const std::vector<SiftOctave>& octaves,
    const SiftExtractionOptions& options, SiftBudgetCut guess,
    TileFilter* filter, std::vector<std::vector<SiftDetection>>* detections) {
  const int n = static_cast<int>(octaves.size());
  std::vector<SiftLevelCounts> counts(n);
  cv::Mat base, next;
  for (int o = 0; o < n; ++o) {
    const SiftOctave& octave = octaves[o];
    if (o + 1 < n) next.create(octave.height >> 1, octave.width >> 1, CV_32F);
    const SiftLevelRange levels{o == 0 ? guess.level : INT_MIN};
    CollectTiles(image, base, octave, SiftFixedLevels(levels), options, filter,
                 &(*detections)[o], &counts[o], o + 1 < n ? &next : nullptr);
    std::swap(base, next);
  }
  const size_t budget = static_cast<size_t>(options.max_num_features);
  size_t coarser = 0;  // detections in the octaves coarser than o
  int o = n - 1;
  for (; o > 0; --o) {
    const size_t in_octave = SiftDetectionsIn(counts[o], {});
    if (coarser + in_octave > budget) break;
    coarser += in_octave;
  }
  for (int finer = o - 1; finer >= 0; --finer) (*detections)[finer].clear();
  const SiftBudgetCut cut{
      o, SiftFinestKeptLevel(coarser, counts[o], options.max_num_features)};
  if (o == 0) {
    const SiftLevelRange missed =
        SiftMissedLevels(counts[0], cut.level, guess.level);
    if (!missed.empty()) {
      CollectTiles(image, cv::Mat(), octaves[0], SiftFixedLevels(missed),
                   options, filter, &(*detections)[0], nullptr);
    }
  }
  return cut;
}

// Octaves in tiles of `tile_size` octave pixels plus a margin wide enough
// that every kept value equals the whole-image one. COLMAP keeps whole DoG
// levels from the coarsest down until max_num_features detections are
// passed, so finer octaves past that point are never needed (as the GPU
// path does): on a 3200 x 2400 image the upsampled octave is then never
// searched or described. Which octave passes the budget is guessed from
// the thread's last image of the same size: the finest, and the octaves
// are built in one pass (DetectFinestFirst); another, and that octave's
// levels are counted before any is described (DetectCoarsestFirst). The
// features are the same whatever the guess. Peak memory is one tile's
// scale space plus the octaves' bases.
void DetectTiled(const cv::Mat& image, const SiftExtractionOptions& options,
                 SiftFeatureCollector* collector) {
  static thread_local TileFilter filter;
  struct LastImage {
    int width = 0, height = 0;
    SiftBudgetCut cut;
  };
  static thread_local LastImage last;
  const std::vector<SiftOctave> octaves =
      PlanSiftOctaves(image.cols, image.rows, options, true);
  std::vector<std::vector<SiftDetection>> detections(octaves.size());
  const SiftBudgetCut guess =
      last.width == image.cols && last.height == image.rows ? last.cut
                                                            : SiftBudgetCut{};
  const SiftBudgetCut cut =
      guess.octave == 0 ? DetectFinestFirst(image, octaves, options, guess,
                                            &filter, &detections)
                        : DetectCoarsestFirst(image, octaves, options, guess,
                                              &filter, &detections);
  last = {image.cols, image.rows, cut};
  for (auto& octave : detections) collector->AddOctave(&octave);
}

// The CPU backend: VLFeat's SIFT, driven as COLMAP 3.8 drives it, so its
// features match COLMAP's CPU SIFT.
class VlfeatSiftExtractor : public FeatureExtractor {
 public:
  explicit VlfeatSiftExtractor(const SiftExtractionOptions& options)
      : FeatureExtractor(options) {}
  ComputeBackend backend() const override { return ComputeBackend::kCpu; }

 protected:
  ComputeBackend Detect(const cv::Mat& gray, FeatureKeypoints* keypoints,
                        FeatureDescriptors* descriptors) const override;
};

ComputeBackend VlfeatSiftExtractor::Detect(
    const cv::Mat& gray, FeatureKeypoints* keypoints,
    FeatureDescriptors* descriptors) const {
  keypoints->clear();
  *descriptors = FeatureDescriptors(0, 128);
  if (gray.cols < 16 || gray.rows < 16) return ComputeBackend::kCpu;
  std::vector<float> table = SiftPixelTable();
  cv::Mat image;
  cv::LUT(gray, cv::Mat(1, 256, CV_32F, table.data()), image);
  // Tiles only where an octave is larger than one tile, and for the usual
  // first octaves (-1: upsampled, 0); else the whole scale space at once.
  SiftFeatureCollector collector;
  if (SiftUsesTiles(gray.cols, gray.rows, options_)) {
    DetectTiled(image, options_, &collector);
  } else {
    DetectWhole(image, options_, &collector);
  }
  collector.Finish(options_.max_num_features, keypoints, descriptors);
  return ComputeBackend::kCpu;
}

}  // namespace

size_t EstimateSiftBytes(int width, int height,
                         const SiftExtractionOptions& options) {
  const double scale =
      std::min(1.0, static_cast<double>(options.max_image_size) /
                        std::max({width, height, 1}));
  const double detect_w = std::round(width * scale);
  const double detect_h = std::round(height * scale);
  const double octave = std::pow(2.0, -options.first_octave);
  double space_w = detect_w * octave, space_h = detect_h * octave;
  // Tiled (feature/sift_plan.h): one tile's scale space at a time.
  if (SiftUsesTiles(static_cast<int>(detect_w), static_cast<int>(detect_h),
                    options)) {
    const double one_tile = options.tile_size + 2 * SiftTileMargin(options);
    space_w = std::min(space_w, one_tile);
    space_h = std::min(space_h, one_tile);
  }
  // Bytes a pixel: 4 decoding (colour + grey); 11 for the detection image
  // (bytes, floats, and the stitched bases of the octaves after the first,
  // 4 x (1 + 1/4 + ...)); 88 for VLFeat's scale space (6 Gaussian, 5 DoG,
  // 10 gradient levels and a buffer, floats).
  const double bytes = 4.0 * width * height + 11.0 * detect_w * detect_h +
                       88.0 * space_w * space_h;
  return static_cast<size_t>(bytes);
}

void SiftExtractionOptions::Check() const {
  if (max_image_size < 16)
    throw std::invalid_argument("max_image_size must be >= 16");
  if (max_num_features < 1)
    throw std::invalid_argument("max_num_features must be >= 1");
  if (num_octaves < 1 || octave_resolution < 1) {
    throw std::invalid_argument(
        "num_octaves and octave_resolution must be >= 1");
  }
  if (first_octave < -1 || first_octave > 3) {
    throw std::invalid_argument("first_octave must lie in [-1, 3]");
  }
  if (!(peak_threshold > 0) || !(edge_threshold > 0)) {
    throw std::invalid_argument("peak and edge thresholds must be > 0");
  }
  if (max_num_orientations < 1 || max_num_orientations > 4) {
    throw std::invalid_argument("max_num_orientations must lie in [1, 4]");
  }
  if (tile_size < 0 || (tile_size > 0 && (tile_size < 64 || tile_size % 2))) {
    throw std::invalid_argument("tile_size must be 0 or an even number >= 64");
  }
}

std::unique_ptr<FeatureExtractor> CreateVlfeatSiftExtractor(
    const SiftExtractionOptions& options) {
  options.Check();
  return std::make_unique<VlfeatSiftExtractor>(options);
}

std::unique_ptr<FeatureExtractor> FeatureExtractor::Create(
    const SiftExtractionOptions& options, const ComputeRegistry& registry) {
  options.Check();
  return registry.Create<FeatureExtractor, SiftExtractionOptions>(
      options.compute, "SIFT", options, [](const SiftExtractionOptions& o) {
        return std::make_unique<VlfeatSiftExtractor>(o);
      });
}

namespace {

// The size an image of `original` size is detected at (max_image_size).
cv::Size DetectionSize(cv::Size original, int max_image_size) {
  const int max_side = std::max(original.width, original.height);
  if (max_side <= max_image_size) return original;
  const double factor = static_cast<double>(max_image_size) / max_side;
  return {std::max(1, static_cast<int>(std::round(original.width * factor))),
          std::max(1, static_cast<int>(std::round(original.height * factor)))};
}

}  // namespace

int FeatureExtractor::DecodeReduction(cv::Size original) const {
  // The detection size rounds side * max_image_size / max_side, no more than
  // the decoded side while that holds max_image_size on the long side.
  return LargestDecodeReduction(std::max(original.width, original.height),
                                options_.max_image_size);
}

ComputeBackend FeatureExtractor::Extract(
    const cv::Mat& gray, FeatureKeypoints* keypoints,
    FeatureDescriptors* descriptors) const {
  return Extract(gray, gray.size(), keypoints, descriptors);
}

ComputeBackend FeatureExtractor::Extract(
    const cv::Mat& gray, cv::Size original, FeatureKeypoints* keypoints,
    FeatureDescriptors* descriptors) const {
  if (gray.type() != CV_8UC1) {
    throw std::invalid_argument("FeatureExtractor needs an 8-bit grey image");
  }
  const cv::Size size = DetectionSize(original, options_.max_image_size);
  if (gray.cols < size.width || gray.rows < size.height) {
    throw std::invalid_argument(
        "FeatureExtractor: the decoded image is smaller than the detection "
        "size");
  }
  if (size == original && gray.size() == original) {
    return Detect(gray, keypoints, descriptors);
  }
  cv::Mat small = gray;
  if (gray.size() != size) {
    cv::resize(gray, small, size, 0, 0, cv::INTER_AREA);
  }
  const ComputeBackend backend = Detect(small, keypoints, descriptors);
  // Back to original pixels (corner-origin convention: plain scaling).
  const float sx = static_cast<float>(original.width) / size.width;
  const float sy = static_cast<float>(original.height) / size.height;
  for (FeatureKeypoint& k : *keypoints) {
    k.x *= sx;
    k.y *= sy;
    k.a11 *= sx;
    k.a12 *= sx;
    k.a21 *= sy;
    k.a22 *= sy;
  }
  return backend;
}

cv::Mat ReadGreyImage(const std::string& path, const ImageReadOptions& options,
                      int reduction, ImageFileInfo* stored) {
  const cv::Mat color =
      ReadImageFileReduced(path, cv::IMREAD_COLOR, reduction, options, stored);
  // Rec. 709 luma, rounded, as FreeImage (and so COLMAP) converts.
  cv::Mat grey(color.size(), CV_8UC1);
  for (int y = 0; y < color.rows; ++y) {
    const cv::Vec3b* in = color.ptr<cv::Vec3b>(y);
    uint8_t* out = grey.ptr<uint8_t>(y);
    for (int x = 0; x < color.cols; ++x) {
      const double luma =
          0.2126 * in[x][2] + 0.7152 * in[x][1] + 0.0722 * in[x][0];
      out[x] = static_cast<uint8_t>(std::min(255.0, luma + 0.5));
    }
  }
  return grey;
}

cv::Mat ReadGreyImage(const std::string& path,
                      const ImageReadOptions& options) {
  return ReadGreyImage(path, options, 1, nullptr);
}

}  // namespace obsfm
