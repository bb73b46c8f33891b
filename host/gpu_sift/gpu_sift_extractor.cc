#include "host/gpu_sift/gpu_sift_extractor.h"

#include <spdlog/spdlog.h>

#include <climits>
#include <cmath>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "host/gpu_sift/kernel_image_ops.h"
#include "obsfm/compute/image_ops.h"
#include "obsfm/feature/sift_plan.h"
#include "sift_numerics.h"  // shaders/include: the expn table
#include "sift_params.h"    // shaders/include: the kernels' parameters

namespace obsfm::gpu {
namespace {

// The kernels' parameter structs, from the fields the kernels declare.
struct IngestParams {
  sift_ingest_PARAMS
};
struct CropParams {
  sift_crop_PARAMS
};
struct DogParams {
  sift_dog_PARAMS
};
struct ExtremaParams {
  sift_extrema_PARAMS
};
struct RefineParams {
  sift_refine_PARAMS
};
struct GradientParams {
  sift_gradient_PARAMS
};
struct OrientationParams {
  sift_orientation_PARAMS
};
struct DescriptorParams {
  sift_descriptor_PARAMS
};
struct FinishParams {
  sift_finish_PARAMS
};
struct DownsampleParams {
  sift_downsample_PARAMS
};
struct CompactCountParams {
  compact_count_PARAMS
};
struct CompactScanParams {
  compact_scan_PARAMS
};
struct CompactWriteParams {
  compact_write_PARAMS
};

constexpr int kGaussLevels = 6;      // s = -1 .. S + 1 (S = 3)
constexpr int kDogLevels = 5;        // s = -1 .. S
constexpr int kDetectLevels = 3;     // s = 0 .. S - 1
constexpr double kCoreSlack = 0.01;  // px: the host decides exactly

// The smallest float >= v: `f >= v` for floats f, as VLFeat compares
// float DoG values with the double 0.8 * peak_threshold.
float FloatAtLeast(double v) {
  float f = static_cast<float>(v);
  if (f < v) f = std::nextafter(f, INFINITY);
  return f;
}

// A device buffer that grows to what a tile needs.
struct Slot {
  KernelDevice::BufferId id = -1;
  size_t bytes = 0;
};

class GpuSiftExtractor : public FeatureExtractor {
 public:
  GpuSiftExtractor(std::unique_ptr<KernelDevice> device,
                   const SiftExtractionOptions& options)
      : FeatureExtractor(options),
        device_(std::move(device)),
        cpu_(CreateVlfeatSiftExtractor(options)) {
    if (!GpuSiftImplements(options)) {
      throw std::invalid_argument(
          "the GPU SIFT implements first_octave -1 and 0 and "
          "octave_resolution 3 only");
    }
    const std::vector<float> table = SiftPixelTable();
    lut_ = Upload(table.data(), table.size() * sizeof(float));
    const std::vector<float> expn = SiftExpnTable();
    expn_ = Upload(expn.data(), expn.size() * sizeof(float));
    for (bool first : {true, false}) {
      const SiftBlurs blurs = SiftOctaveBlurs(options, first);
      std::vector<Weights>& out = first ? first_blurs_ : blurs_;
      if (blurs.base > 0) out.push_back(MakeWeights(blurs.base));
      for (double sigma : blurs.levels) out.push_back(MakeWeights(sigma));
      (first ? first_base_blur_ : base_blur_) = blurs.base > 0;
    }
  }

  ComputeBackend backend() const override { return device_->backend(); }

  SiftFirstOctave FirstOctave(const cv::Mat& gray) const;
  KernelDevice* device() const { return device_.get(); }

 protected:
  ComputeBackend Detect(const cv::Mat& gray, FeatureKeypoints* keypoints,
                        FeatureDescriptors* descriptors) const override {
    keypoints->clear();
    *descriptors = FeatureDescriptors(0, 128);
    if (gray.cols < 16 || gray.rows < 16) return backend();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      try {
        DetectOnDevice(gray, keypoints, descriptors);
        return backend();
      } catch (const std::exception& e) {
        // Device lost, out of memory, a driver fault: this image on the
        // CPU path, which gives the same features.
        spdlog::warn(
            "{}: SIFT failed on the device ({}); this image on the CPU",
            device_->name(), e.what());
      }
    }
    return cpu_->Extract(gray, keypoints, descriptors);
  }

 private:
  struct Weights {
    KernelDevice::BufferId id;
    int radius;
  };

  Weights MakeWeights(double sigma) {
    const std::vector<float> w = GaussianKernel(sigma);
    return {Upload(w.data(), w.size() * sizeof(float)),
            static_cast<int>(w.size() / 2)};
  }

  KernelDevice::BufferId Upload(const void* data, size_t bytes) {
    const KernelDevice::BufferId id = device_->Create(bytes);
    device_->Write(id, data, bytes);
    return id;
  }

  // The buffer of `slot`, at least `bytes` (new when it grows).
  KernelDevice::BufferId Ensure(Slot& slot, size_t bytes) const {
    bytes = std::max<size_t>(bytes, 16);
    if (bytes > device_->max_buffer_bytes()) {
      throw std::runtime_error("a SIFT buffer of " + std::to_string(bytes) +
                               " bytes exceeds the device's binding limit");
    }
    if (slot.bytes < bytes) {
      if (slot.id >= 0) device_->Release(slot.id);
      slot.id = device_->Create(bytes);
      slot.bytes = bytes;
    }
    return slot.id;
  }

  template <typename Params>
  void Run(Kernel kernel, std::initializer_list<KernelDevice::BufferId> bufs,
           const Params& params, size_t items) const {
    device_->Run(kernel, bufs, &params, sizeof(params), items);
  }

  // Ordered compaction of n counts into `items` (4 i + j); returns the
  // number of items.
  uint32_t Compact(KernelDevice::BufferId counts, int n, Slot& items) const {
    if (n == 0) return 0;
    const int blocks = (n + OBSFM_COMPACT_BLOCK - 1) / OBSFM_COMPACT_BLOCK;
    const auto sums = Ensure(sums_, blocks * sizeof(uint32_t));
    const auto total = Ensure(total_, sizeof(uint32_t));
    Run(Kernel::kCompactCount, {counts, sums}, CompactCountParams{n},
        static_cast<size_t>(blocks) * OBSFM_GROUP_SIZE);
    Run(Kernel::kCompactScan, {sums, total}, CompactScanParams{blocks},
        OBSFM_GROUP_SIZE);
    uint32_t count = 0;
    device_->Read(total, &count, sizeof(count));
    if (count == 0) return 0;
    const auto out = Ensure(items, count * sizeof(uint32_t));
    Run(Kernel::kCompactWrite, {counts, sums, out}, CompactWriteParams{n},
        static_cast<size_t>(blocks) * OBSFM_GROUP_SIZE);
    return count;
  }

  void UploadImage(const cv::Mat& gray) const;
  void DetectOnDevice(const cv::Mat& gray, FeatureKeypoints* keypoints,
                      FeatureDescriptors* descriptors) const;
  // `index`: the octave's place in the plan (0: from the image).
  void BuildLevels(const SiftOctave& octave, const SiftTile& tile,
                   int index) const;
  void Downsample(const SiftOctave& octave, const SiftTile& tile,
                  KernelDevice::BufferId next_base) const;
  // A tile's kept keypoints as read back: candidate records, the kept
  // list (4 x candidate), orientation counts and angles (4 a keypoint),
  // descriptor words (32 a feature).
  struct TileFeatures {
    std::vector<float> records, angles;
    std::vector<uint32_t> kept, counts, words;
  };
  uint32_t FindCandidates(int width, int height) const;
  int Refine(const SiftTile& tile, int candidates) const;
  // The orientations and descriptors of f.kept (in kept_), f's records and
  // kept list as KeepLevels read and chose them.
  TileFeatures Describe(int width, int height, TileFeatures f) const;
  void AppendDetections(const SiftOctave& octave, const SiftTile& tile,
                        const TileFeatures& features,
                        std::vector<SiftDetection>* out) const;
  void DetectTile(const SiftOctave& octave, const SiftTile& tile,
                  const SiftLevelChoice& levels, SiftLevelCounts* counts,
                  std::vector<SiftDetection>* out) const;
  int KeepLevels(const SiftTile& tile, int candidates, int kept,
                 const SiftLevelChoice& levels, SiftLevelCounts* counts,
                 TileFeatures* f) const;

  std::unique_ptr<KernelDevice> device_;
  std::unique_ptr<FeatureExtractor> cpu_;
  KernelDevice::BufferId lut_ = -1, expn_ = -1;
  std::vector<Weights> first_blurs_, blurs_;
  bool first_base_blur_ = false, base_blur_ = false;
  mutable std::mutex mutex_;
  // The last image's size and where its detections passed the budget.
  mutable int last_width_ = 0, last_height_ = 0;
  mutable SiftBudgetCut last_cut_;
  // Per-tile buffers, grown on demand.
  mutable Slot image_, gauss_, tmp_, dog_, flags_, grad_;
  mutable std::vector<Slot> bases_;  // octave i's base (i > 0)
  mutable Slot candidates_, records_, keep_, kept_, angles_, counts_, features_,
      raw_, descriptors_, sums_, total_;
};

// The 8-bit image, rows packed, padded to whole words.
void GpuSiftExtractor::UploadImage(const cv::Mat& gray) const {
  const size_t bytes = static_cast<size_t>(gray.cols) * gray.rows;
  std::vector<uint8_t> packed((bytes + 3) / 4 * 4, 0);
  for (int y = 0; y < gray.rows; ++y) {
    std::copy(gray.ptr<uint8_t>(y), gray.ptr<uint8_t>(y) + gray.cols,
              packed.data() + static_cast<size_t>(y) * gray.cols);
  }
  device_->Write(Ensure(image_, packed.size()), packed.data(), packed.size());
}

SiftFirstOctave GpuSiftExtractor::FirstOctave(const cv::Mat& gray) const {
  std::lock_guard<std::mutex> lock(mutex_);
  UploadImage(gray);
  const SiftOctave octave =
      PlanSiftOctaves(gray.cols, gray.rows, options_, false).front();
  const SiftTile& t = octave.tiles.front();
  BuildLevels(octave, t, 0);
  const int w = octave.width, h = octave.height, pixels = w * h;
  const uint32_t n = FindCandidates(w, h);
  const auto dog = dog_.id;
  const auto grad = Ensure(grad_, 2 * kDetectLevels * pixels * sizeof(float));
  Run(Kernel::kSiftGradient, {gauss_.id, grad},
      GradientParams{w, h, kDetectLevels},
      static_cast<size_t>(kDetectLevels) * pixels);
  SiftFirstOctave out;
  std::vector<float> levels(kGaussLevels * static_cast<size_t>(pixels));
  device_->Read(gauss_.id, levels.data(), levels.size() * sizeof(float));
  for (int l = 0; l < kGaussLevels; ++l) {
    out.gauss.push_back(cv::Mat(h, w, CV_32F, &levels[l * pixels]).clone());
  }
  device_->Read(dog, levels.data(), kDogLevels * pixels * sizeof(float));
  for (int l = 0; l < kDogLevels; ++l) {
    out.dog.push_back(cv::Mat(h, w, CV_32F, &levels[l * pixels]).clone());
  }
  std::vector<float> gradients(2 * kDetectLevels * static_cast<size_t>(pixels));
  device_->Read(grad, gradients.data(), gradients.size() * sizeof(float));
  for (int l = 0; l < kDetectLevels; ++l) {
    out.grad.push_back(
        cv::Mat(h, w, CV_32FC2, &gradients[2 * l * pixels]).clone());
  }
  std::vector<uint32_t> items(n);
  if (n > 0) device_->Read(candidates_.id, items.data(), n * sizeof(uint32_t));
  for (uint32_t item : items) {
    const int i = static_cast<int>(item / 4);
    out.candidates.emplace_back(i / pixels, (i / w) % h, i % w);
  }
  return out;
}

// COLMAP keeps whole DoG levels from the coarsest down until
// max_num_features detections are passed, so finer octaves past that point
// are never needed: first every octave's base, finest first (blurs only),
// then detection from the coarsest octave down, stopping after the octave
// that passes the budget, whose finer levels are not described
// (DescribeSiftOctave). The same features as detecting everything (the
// collector applies the rule to what was detected); on a 3200 x 2400 image the
// upsampled first octave is then blurred but never described.
void GpuSiftExtractor::DetectOnDevice(const cv::Mat& gray,
                                      FeatureKeypoints* keypoints,
                                      FeatureDescriptors* descriptors) const {
  UploadImage(gray);
  const bool tiled = SiftUsesTiles(gray.cols, gray.rows, options_);
  const std::vector<SiftOctave> octaves =
      PlanSiftOctaves(gray.cols, gray.rows, options_, tiled);
  const int n = static_cast<int>(octaves.size());
  if (static_cast<int>(bases_.size()) < n) bases_.resize(n);
  for (int o = 0; o + 1 < n; ++o) {
    const SiftOctave& octave = octaves[o];
    Ensure(bases_[o + 1], static_cast<size_t>(octave.width >> 1) *
                              (octave.height >> 1) * sizeof(float));
    for (const SiftTile& tile : octave.tiles) {
      BuildLevels(octave, tile, o);
      Downsample(octave, tile, bases_[o + 1].id);
    }
  }
  std::vector<std::vector<SiftDetection>> detections(n);
  const SiftBudgetCut guess =
      last_width_ == gray.cols && last_height_ == gray.rows ? last_cut_
                                                            : SiftBudgetCut{};
  last_cut_ = DetectSiftOctavesCoarsestFirst(
      n, options_.max_num_features, guess,
      [&](int o, size_t coarser, int from) {
        return DescribeSiftOctave(
            octaves[o].tiles.size(), coarser, from, options_.max_num_features,
            [&](const SiftLevelChoice& levels, SiftLevelCounts* counts) {
              for (const SiftTile& tile : octaves[o].tiles) {
                BuildLevels(octaves[o], tile, o);
                DetectTile(octaves[o], tile, levels, counts, &detections[o]);
              }
            });
      });
  last_width_ = gray.cols;
  last_height_ = gray.rows;
  SiftFeatureCollector collector;
  for (auto& octave : detections) collector.AddOctave(&octave);
  collector.Finish(options_.max_num_features, keypoints, descriptors);
}

// Level s_min of the tile (from the image, or the octave's base), then the
// Gaussian levels, each blurred from the one before, columns then rows.
void GpuSiftExtractor::BuildLevels(const SiftOctave& octave, const SiftTile& t,
                                   int index) const {
  const bool first = index == 0;
  const int w = t.rx1 - t.rx0, h = t.ry1 - t.ry0, pixels = w * h;
  const auto gauss = Ensure(gauss_, kGaussLevels * pixels * sizeof(float));
  const auto tmp = Ensure(tmp_, pixels * sizeof(float));
  if (first) {
    const bool up = octave.octave == -1;
    IngestParams p{};
    p.image_width = up ? octave.width / 2 : octave.width;
    p.x0 = up ? t.rx0 / 2 : t.rx0;
    p.y0 = up ? t.ry0 / 2 : t.ry0;
    p.in_width = up ? (t.rx1 + 1) / 2 - t.rx0 / 2 : w;
    p.in_height = up ? (t.ry1 + 1) / 2 - t.ry0 / 2 : h;
    p.upsample = up ? 1 : 0;
    p.dst_offset = 0;
    Run(Kernel::kSiftIngest, {image_.id, lut_, gauss}, p, pixels);
  } else {
    const CropParams p{octave.width, t.rx0, t.ry0, w, h};
    Run(Kernel::kSiftCrop, {bases_[index].id, gauss}, p, pixels);
  }
  const std::vector<Weights>& blurs = first ? first_blurs_ : blurs_;
  const bool base_blur = first ? first_base_blur_ : base_blur_;
  for (size_t b = 0; b < blurs.size(); ++b) {
    const int level = base_blur ? static_cast<int>(b) - 1 : static_cast<int>(b);
    const int src = std::max(level, 0) * pixels;
    const int dst = (level + 1) * pixels;
    RunGaussianBlur(*device_, {gauss, tmp, gauss, blurs[b].id, src, dst}, w, h,
                    blurs[b].radius);
  }
}

// DoG of the Gaussian levels, extrema flags, and their ordered list in
// candidates_ (VLFeat's scan order); returns their number.
uint32_t GpuSiftExtractor::FindCandidates(int w, int h) const {
  const int pixels = w * h;
  const auto dog = Ensure(dog_, kDogLevels * pixels * sizeof(float));
  const auto flags = Ensure(flags_, kDetectLevels * pixels * sizeof(uint32_t));
  // Bytes for the bench's rates: each plane in and out once.
  const double plane_bytes = 4.0 * pixels;
  device_->CountWork(Kernel::kSiftDog, 0, (2 * kDogLevels + 1) * plane_bytes);
  device_->CountWork(Kernel::kSiftExtrema, 0,
                     (kDogLevels + kDetectLevels) * plane_bytes);
  Run(Kernel::kSiftDog, {gauss_.id, dog}, DogParams{pixels, kDogLevels},
      static_cast<size_t>(kDogLevels) * pixels);
  Run(Kernel::kSiftExtrema, {dog, flags},
      ExtremaParams{w, h, kDetectLevels,
                    FloatAtLeast(0.8 * options_.peak_threshold)},
      static_cast<size_t>(kDetectLevels) * pixels);
  return Compact(flags, kDetectLevels * pixels, candidates_);
}

// The next octave's base from this tile's core: level s_best = S - 1 at
// even pixels (VLFeat's copy_and_downsample).
void GpuSiftExtractor::Downsample(const SiftOctave& octave, const SiftTile& t,
                                  KernelDevice::BufferId next_base) const {
  const int w = t.rx1 - t.rx0, pixels = w * (t.ry1 - t.ry0);
  DownsampleParams p{};
  p.tile_width = w;
  p.level_offset = options_.octave_resolution * pixels;  // index S
  p.rx0 = t.rx0;
  p.ry0 = t.ry0;
  p.x_begin = t.cx0 / 2;
  p.y_begin = t.cy0 / 2;
  p.x_end = std::min(octave.width >> 1, (t.cx1 + 1) / 2);
  p.y_end = std::min(octave.height >> 1, (t.cy1 + 1) / 2);
  p.base_width = octave.width >> 1;
  if (p.x_end > p.x_begin && p.y_end > p.y_begin) {
    Run(Kernel::kSiftDownsample, {gauss_.id, next_base}, p,
        static_cast<size_t>(p.x_end - p.x_begin) * (p.y_end - p.y_begin));
  }
}

void GpuSiftExtractor::DetectTile(const SiftOctave& octave, const SiftTile& t,
                                  const SiftLevelChoice& levels,
                                  SiftLevelCounts* counts,
                                  std::vector<SiftDetection>* out) const {
  const int w = t.rx1 - t.rx0, h = t.ry1 - t.ry0;
  const int candidates = static_cast<int>(FindCandidates(w, h));
  int kept = candidates > 0 ? Refine(t, candidates) : 0;
  TileFeatures f;
  if (kept > 0) kept = KeepLevels(t, candidates, kept, levels, counts, &f);
  if (kept > 0) AppendDetections(octave, t, Describe(w, h, std::move(f)), out);
}

// Whether a refined record lies in the tile's core, as AppendDetections
// decides (in double).
bool InCore(const float* record, const SiftTile& t) {
  const double u = record[0] + static_cast<double>(record[3]) + t.rx0;
  const double v = record[1] + static_cast<double>(record[4]) + t.ry0;
  return u >= t.core_x0() && u < t.core_x1() && v >= t.core_y0() &&
         v < t.core_y1();
}

// Counts the kept keypoints in the core a level (into *counts) and leaves
// in kept_ those at the levels `levels` chooses; returns how many. The
// candidates' records and the chosen list go into *f.
int GpuSiftExtractor::KeepLevels(const SiftTile& t, int candidates, int kept,
                                 const SiftLevelChoice& levels,
                                 SiftLevelCounts* counts,
                                 TileFeatures* f) const {
  std::vector<float>& records = f->records;
  records.resize(static_cast<size_t>(candidates) * OBSFM_SIFT_RECORD);
  std::vector<uint32_t> items(kept);
  device_->Read(records_.id, records.data(), records.size() * sizeof(float));
  device_->Read(kept_.id, items.data(), items.size() * sizeof(uint32_t));
  auto level = [&](uint32_t item) {
    return static_cast<int>(records[(item / 4) * OBSFM_SIFT_RECORD + 2]);
  };
  SiftLevelCounts tile;
  for (const uint32_t item : items) {
    if (InCore(&records[(item / 4) * OBSFM_SIFT_RECORD], t))
      ++tile[level(item)];
  }
  if (counts) {
    for (const auto& [l, n] : tile) (*counts)[l] += n;
  }
  const SiftLevelRange range = levels(tile);
  for (const uint32_t item : items) {
    if (range.Contains(level(item))) f->kept.push_back(item);
  }
  if (!f->kept.empty() && f->kept.size() < items.size()) {
    device_->Write(kept_.id, f->kept.data(), f->kept.size() * sizeof(uint32_t));
  }
  return static_cast<int>(f->kept.size());
}

// VLFeat's refinement of the candidates and the ordered list of those kept
// (in kept_, their records in records_); returns how many.
int GpuSiftExtractor::Refine(const SiftTile& t, int candidates) const {
  const int S = options_.octave_resolution;
  const auto records =
      Ensure(records_, candidates * OBSFM_SIFT_RECORD * sizeof(float));
  const auto keep = Ensure(keep_, candidates * sizeof(uint32_t));
  RefineParams p{};
  p.count = candidates;
  p.width = t.rx1 - t.rx0;
  p.height = t.ry1 - t.ry0;
  p.levels = S;
  p.peak_threshold = static_cast<float>(options_.peak_threshold);
  p.edge_threshold = static_cast<float>(options_.edge_threshold);
  p.sigma0 = static_cast<float>(SiftSigma0(options_));
  p.octave_resolution = static_cast<float>(S);
  p.core_x0 = static_cast<float>(t.core_x0() - t.rx0 - kCoreSlack);
  p.core_y0 = static_cast<float>(t.core_y0() - t.ry0 - kCoreSlack);
  p.core_x1 = static_cast<float>(t.core_x1() - t.rx0 + kCoreSlack);
  p.core_y1 = static_cast<float>(t.core_y1() - t.ry0 + kCoreSlack);
  Run(Kernel::kSiftRefine, {dog_.id, candidates_.id, records, keep}, p,
      candidates);
  return static_cast<int>(Compact(keep, candidates, kept_));
}

// Gradients, orientations and descriptors of the kept keypoints, read
// back.
GpuSiftExtractor::TileFeatures GpuSiftExtractor::Describe(
    int w, int h, TileFeatures f) const {
  const int kept = static_cast<int>(f.kept.size());
  const int pixels = w * h;
  const auto grad = Ensure(grad_, 2 * kDetectLevels * pixels * sizeof(float));
  const auto angles = Ensure(angles_, 4 * kept * sizeof(float));
  const auto counts = Ensure(counts_, kept * sizeof(uint32_t));
  // A level in, magnitude and angle out.
  device_->CountWork(Kernel::kSiftGradient, 0, 12.0 * kDetectLevels * pixels);
  Run(Kernel::kSiftGradient, {gauss_.id, grad},
      GradientParams{w, h, kDetectLevels},
      static_cast<size_t>(kDetectLevels) * pixels);
  Run(Kernel::kSiftOrientation,
      {grad, records_.id, kept_.id, angles, counts, expn_},
      OrientationParams{kept, w, h, options_.max_num_orientations,
                        options_.upright ? 1 : 0},
      kept);
  const uint32_t features = Compact(counts, kept, features_);
  if (features > 0) {
    const auto raw = Ensure(raw_, features * 128 * sizeof(float));
    const auto desc = Ensure(descriptors_, features * 32 * sizeof(uint32_t));
    Run(Kernel::kSiftDescriptor,
        {grad, records_.id, kept_.id, angles, features_.id, raw, expn_},
        DescriptorParams{static_cast<int>(features), w, h},
        features * size_t{16});
    Run(Kernel::kSiftFinish, {raw, desc},
        FinishParams{static_cast<int>(features), options_.root_sift ? 1 : 0},
        features);
    f.words.resize(static_cast<size_t>(features) * 32);
    device_->Read(desc, f.words.data(), f.words.size() * sizeof(uint32_t));
  }
  auto read = [&](auto& v, KernelDevice::BufferId id, size_t n) {
    v.resize(n);
    device_->Read(id, v.data(), n * sizeof(v[0]));
  };
  read(f.counts, counts, kept);
  read(f.angles, angles, 4 * static_cast<size_t>(kept));
  return f;
}

void GpuSiftExtractor::AppendDetections(const SiftOctave& octave,
                                        const SiftTile& t,
                                        const TileFeatures& f,
                                        std::vector<SiftDetection>* out) const {
  const int S = options_.octave_resolution;
  // Keypoints in image pixels as CollectOctave makes them; the core test in
  // double as the CPU path does.
  const double scale = octave.scale();
  const double sigma0 = SiftSigma0(options_);
  size_t feature = 0;
  for (size_t k = 0; k < f.kept.size(); ++k) {
    const float* r = &f.records[(f.kept[k] / 4) * OBSFM_SIFT_RECORD];
    const double u = r[0] + static_cast<double>(r[3]) + t.rx0;
    const double v = r[1] + static_cast<double>(r[4]) + t.ry0;
    const size_t first_feature = feature;
    feature += f.counts[k];
    if (!InCore(r, t)) continue;
    SiftDetection d;
    d.level = static_cast<int>(r[2]);
    d.ix = static_cast<int>(r[0]) + t.rx0;
    d.iy = static_cast<int>(r[1]) + t.ry0;
    const double sn = r[2] + static_cast<double>(r[5]);
    const float sigma =
        static_cast<float>(sigma0 * std::pow(2.0, sn / S) * scale);
    const float x = static_cast<float>(u * scale);
    const float y = static_cast<float>(v * scale);
    for (uint32_t o = 0; o < f.counts[k]; ++o) {
      d.keypoints.push_back(FeatureKeypoint::FromScaleOrientation(
          x + 0.5f, y + 0.5f, sigma, f.angles[4 * k + o]));
      d.descriptors.push_back(
          UnpackSiftDescriptor(&f.words[(first_feature + o) * 32]));
    }
    out->push_back(std::move(d));
  }
}

}  // namespace

SiftFirstOctave BuildFirstOctave(const FeatureExtractor& extractor,
                                 const cv::Mat& gray) {
  const auto* gpu = dynamic_cast<const GpuSiftExtractor*>(&extractor);
  if (!gpu) throw std::invalid_argument("not a GPU SIFT extractor");
  return gpu->FirstOctave(gray);
}

std::vector<float> SiftExpnTable() {
  std::vector<float> table(OBSFM_SIFT_EXPN_TABLE_SIZE);
  for (int i = 0; i < OBSFM_SIFT_EXPN_TABLE_SIZE; ++i) {
    table[i] = obsfm_expn_table(i);
  }
  return table;
}

bool GpuSiftImplements(const SiftExtractionOptions& options) {
  return options.first_octave >= -1 && options.first_octave <= 0 &&
         options.octave_resolution == 3;
}

KernelDevice* GpuSiftDevice(const FeatureExtractor& extractor) {
  const auto* gpu = dynamic_cast<const GpuSiftExtractor*>(&extractor);
  return gpu ? gpu->device() : nullptr;
}

std::unique_ptr<FeatureExtractor> CreateGpuSiftExtractor(
    std::unique_ptr<KernelDevice> device,
    const SiftExtractionOptions& options) {
  options.Check();
  return std::make_unique<GpuSiftExtractor>(std::move(device), options);
}

}  // namespace obsfm::gpu
