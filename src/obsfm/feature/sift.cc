#include "obsfm/feature/sift.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <tuple>

extern "C" {
#include <vl/sift.h>
}

namespace obsfm {
namespace {

using DescriptorBytes = Eigen::Matrix<uint8_t, 1, 128>;

// A VLFeat descriptor as COLMAP stores it: normalised (DescriptorsToBytes)
// and in Lowe's (UBC) layout, which SiftGPU and COLMAP use; VLFeat orders
// the 8 orientation bins of each spatial cell the other way round.
DescriptorBytes VlfeatToUbcBytes(const Eigen::Matrix<float, 1, 128>& vlfeat,
                                 bool root_sift) {
  static constexpr int kBin[8] = {0, 7, 6, 5, 4, 3, 2, 1};
  const FeatureDescriptors bytes =
      DescriptorsToBytes(Eigen::MatrixXf(vlfeat), root_sift);
  DescriptorBytes ubc;
  for (int cell = 0; cell < 16; ++cell) {
    for (int b = 0; b < 8; ++b)
      ubc[8 * cell + kBin[b]] = bytes(0, 8 * cell + b);
  }
  return ubc;
}

// Features of one DoG level (VLFeat's `is`) of one octave.
// Descriptors are bytes at once: all levels are held until the finest
// ones are dropped for max_num_features.
struct SiftLevel {
  int detected = 0;  // before extra orientations
  FeatureKeypoints keypoints;
  std::vector<DescriptorBytes> descriptors;
};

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

// Where a tile's keypoints go: tile octave pixels -> image pixels.
struct TileFrame {
  double octave_x0 = 0, octave_y0 = 0;  // tile origin in octave pixels
  double octave_scale = 1;              // image pixels per octave pixel
  // Core in octave pixels: keypoints outside it belong to other tiles.
  double core_x0 = -1e300, core_y0 = -1e300, core_x1 = 1e300, core_y1 = 1e300;
};

struct Detection {
  int level = 0;
  int iy = 0, ix = 0;          // octave pixel, for VLFeat's scan order
  FeatureKeypoints keypoints;  // one per orientation
  std::vector<DescriptorBytes> descriptors;
};

// Detects in the octave VLFeat has just built and appends what lies in the
// core, with orientations and descriptors, in VLFeat's order.
void CollectOctave(VlSiftFilt* sift, const TileFrame& frame,
                   const SiftExtractionOptions& options,
                   std::vector<Detection>* out) {
  vl_sift_detect(sift);
  const VlSiftKeypoint* detected = vl_sift_get_keypoints(sift);
  const int count = vl_sift_get_nkeypoints(sift);
  const double xper = std::pow(2.0, vl_sift_get_octave_index(sift));
  for (int i = 0; i < count; ++i) {
    const VlSiftKeypoint& k = detected[i];
    const double u = k.x / xper + frame.octave_x0;
    const double v = k.y / xper + frame.octave_y0;
    if (u < frame.core_x0 || u >= frame.core_x1 || v < frame.core_y0 ||
        v >= frame.core_y1) {
      continue;
    }
    Detection d;
    d.level = k.is;
    d.ix = k.ix + static_cast<int>(frame.octave_x0);
    d.iy = k.iy + static_cast<int>(frame.octave_y0);
    double angles[4] = {0, 0, 0, 0};
    const int orientations =
        options.upright ? 1
                        : vl_sift_calc_keypoint_orientations(sift, angles, &k);
    const float x = static_cast<float>(u * frame.octave_scale);
    const float y = static_cast<float>(v * frame.octave_scale);
    const float sigma = static_cast<float>(k.sigma / xper * frame.octave_scale);
    for (int o = 0; o < std::min(orientations, options.max_num_orientations);
         ++o) {
      // VLFeat puts pixel centres at integers; COLMAP at +0.5.
      d.keypoints.push_back(FeatureKeypoint::FromScaleOrientation(
          x + 0.5f, y + 0.5f, sigma, static_cast<float>(angles[o])));
      Eigen::Matrix<float, 1, 128> descriptor;
      vl_sift_calc_keypoint_descriptor(sift, descriptor.data(), &k, angles[o]);
      d.descriptors.push_back(VlfeatToUbcBytes(descriptor, options.root_sift));
    }
    out->push_back(std::move(d));
  }
}

// Groups one octave's detections by level, in VLFeat's scan order.
void AppendLevels(std::vector<Detection>* detections,
                  std::vector<SiftLevel>* levels) {
  std::stable_sort(detections->begin(), detections->end(),
                   [](const Detection& a, const Detection& b) {
                     return std::tie(a.level, a.iy, a.ix) <
                            std::tie(b.level, b.iy, b.ix);
                   });
  int previous = INT32_MIN;
  for (Detection& d : *detections) {
    if (d.level != previous) {
      levels->emplace_back();
      previous = d.level;
    }
    SiftLevel& level = levels->back();
    ++level.detected;
    for (size_t o = 0; o < d.keypoints.size(); ++o) {
      level.keypoints.push_back(d.keypoints[o]);
      level.descriptors.push_back(d.descriptors[o]);
    }
  }
  detections->clear();
}

// The whole scale space at once, as COLMAP runs VLFeat.
std::vector<SiftLevel> DetectWhole(const cv::Mat& image,
                                   const SiftExtractionOptions& options) {
  VlSiftPtr sift = NewVlSift(image.cols, image.rows, options.num_octaves,
                             options.first_octave, options);
  std::vector<SiftLevel> levels;
  std::vector<Detection> detections;
  bool first = true;
  while (true) {
    const int status =
        first ? vl_sift_process_first_octave(sift.get(), image.ptr<float>())
              : vl_sift_process_next_octave(sift.get());
    first = false;
    if (status != VL_ERR_OK) break;
    TileFrame frame;
    frame.octave_scale = std::pow(2.0, vl_sift_get_octave_index(sift.get()));
    CollectOctave(sift.get(), frame, options, &detections);
    AppendLevels(&detections, &levels);
  }
  return levels;
}

int OctaveSize(int image_size, int octave) {
  return octave < 0 ? image_size << -octave : image_size >> octave;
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

// One octave at a time, each in tiles of `tile_size` octave pixels plus a
// margin wide enough that every kept value equals the whole-image one; the
// next octave's base is stitched from the tiles' cores. Peak memory is one
// tile's scale space plus two float images of the input size.
std::vector<SiftLevel> DetectTiled(const cv::Mat& image,
                                   const SiftExtractionOptions& options) {
  const int tile = options.tile_size, margin = SiftTileMargin(options);
  const int S = options.octave_resolution;
  const int s_best = S - 1;  // VLFeat: min(s_min + S, s_max)
  std::vector<SiftLevel> levels;
  std::vector<Detection> detections;
  cv::Mat base;  // octave's level s_min; empty for the first octave
  for (int i = 0; i < options.num_octaves; ++i) {
    const int octave = options.first_octave + i;
    const int width = OctaveSize(image.cols, octave);
    const int height = OctaveSize(image.rows, octave);
    if (width < 1 || height < 1) break;
    const bool last = i + 1 == options.num_octaves;
    cv::Mat next;
    if (!last) next.create(height >> 1, width >> 1, CV_32F);
    const double scale = std::pow(2.0, octave);
    for (int cy0 = 0; cy0 < height; cy0 += tile) {
      for (int cx0 = 0; cx0 < width; cx0 += tile) {
        const int cx1 = std::min(width, cx0 + tile);
        const int cy1 = std::min(height, cy0 + tile);
        int rx0 = std::max(0, cx0 - margin), ry0 = std::max(0, cy0 - margin);
        int rx1 = std::min(width, cx1 + margin);
        int ry1 = std::min(height, cy1 + margin);
        VlSiftPtr sift(nullptr, &vl_sift_delete);
        cv::Mat pixels;
        if (base.empty() && octave == -1) {
          // Input pixels; VLFeat upsamples the tile.
          const cv::Rect input(rx0 / 2, ry0 / 2, (rx1 + 1) / 2 - rx0 / 2,
                               (ry1 + 1) / 2 - ry0 / 2);
          pixels = image(input).clone();
          sift = NewVlSift(input.width, input.height, 1, -1, options);
        } else {
          const cv::Mat& source = base.empty() ? image : base;
          pixels = source(cv::Rect(rx0, ry0, rx1 - rx0, ry1 - ry0)).clone();
          sift = NewVlSift(pixels.cols, pixels.rows, 1, 0, options);
          // The base is already blurred to level s_min: no blur on top.
          if (!base.empty()) {
            sift->sigman = sift->sigma0 * std::pow(sift->sigmak, sift->s_min);
          }
        }
        if (vl_sift_process_first_octave(sift.get(), pixels.ptr<float>()) !=
            VL_ERR_OK) {
          continue;
        }
        TileFrame frame;
        frame.octave_x0 = rx0;
        frame.octave_y0 = ry0;
        frame.octave_scale = scale;
        frame.core_x0 = cx0 == 0 ? -1e300 : cx0;
        frame.core_y0 = cy0 == 0 ? -1e300 : cy0;
        frame.core_x1 = cx1 == width ? 1e300 : cx1;
        frame.core_y1 = cy1 == height ? 1e300 : cy1;
        CollectOctave(sift.get(), frame, options, &detections);
        if (last) continue;
        // Next base = level s_best sampled at even pixels (VLFeat's
        // copy_and_downsample).
        const float* level = vl_sift_get_octave(sift.get(), s_best);
        const int stride = vl_sift_get_octave_width(sift.get());
        for (int y = cy0 / 2; y < std::min(next.rows, (cy1 + 1) / 2); ++y) {
          float* row = next.ptr<float>(y);
          const float* in = level + static_cast<size_t>(2 * y - ry0) * stride;
          for (int x = cx0 / 2; x < std::min(next.cols, (cx1 + 1) / 2); ++x) {
            row[x] = in[2 * x - rx0];
          }
        }
      }
    }
    AppendLevels(&detections, &levels);
    base = next;
  }
  return levels;
}

// The CPU backend: VLFeat's SIFT, driven as COLMAP 3.8 drives it, so its
// features match COLMAP's CPU SIFT.
class VlfeatSiftExtractor : public FeatureExtractor {
 public:
  explicit VlfeatSiftExtractor(const SiftExtractionOptions& options)
      : FeatureExtractor(options) {}
  ComputeBackend backend() const override { return ComputeBackend::kCpu; }

 protected:
  void Detect(const cv::Mat& gray, FeatureKeypoints* keypoints,
              FeatureDescriptors* descriptors) const override;
};

void VlfeatSiftExtractor::Detect(const cv::Mat& gray,
                                 FeatureKeypoints* keypoints,
                                 FeatureDescriptors* descriptors) const {
  keypoints->clear();
  *descriptors = FeatureDescriptors(0, 128);
  if (gray.cols < 16 || gray.rows < 16) return;
  cv::Mat image;
  gray.convertTo(image, CV_32F, 1.0 / 255.0);
  if (!image.isContinuous()) image = image.clone();

  // Tiles only where an octave is larger than one tile, and for the usual
  // first octaves (-1: upsampled, 0); else the whole scale space at once.
  const int first_width = OctaveSize(gray.cols, options_.first_octave);
  const int first_height = OctaveSize(gray.rows, options_.first_octave);
  const int one_tile = options_.tile_size + 2 * SiftTileMargin(options_);
  const bool tiled = options_.tile_size > 0 && options_.first_octave >= -1 &&
                     options_.first_octave <= 0 &&
                     std::max(first_width, first_height) > one_tile;
  std::vector<SiftLevel> levels =
      tiled ? DetectTiled(image, options_) : DetectWhole(image, options_);

  // Keep whole levels from the coarsest down until max_num_features is
  // passed (COLMAP's rule: the limit counts detections, not orientations).
  size_t first_kept = 0;
  int total = 0;
  for (size_t i = levels.size(); i-- > 0;) {
    total += levels[i].detected;
    if (total > options_.max_num_features) {
      first_kept = i;
      break;
    }
  }
  size_t kept = 0;
  for (size_t i = first_kept; i < levels.size(); ++i) {
    kept += levels[i].keypoints.size();
  }
  descriptors->resize(kept, 128);
  keypoints->reserve(kept);
  size_t row = 0;
  for (size_t i = first_kept; i < levels.size(); ++i) {
    for (size_t k = 0; k < levels[i].keypoints.size(); ++k) {
      keypoints->push_back(levels[i].keypoints[k]);
      descriptors->row(row++) = levels[i].descriptors[k];
    }
  }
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
  if (options.tile_size > 0 && options.first_octave >= -1 &&
      options.first_octave <= 0) {
    const double one_tile = options.tile_size + 2 * SiftTileMargin(options);
    space_w = std::min(space_w, one_tile);
    space_h = std::min(space_h, one_tile);
  }
  // Bytes a pixel: 4 decoding (colour + grey); 9 for the detection image
  // (bytes, floats, the stitched next octave); 88 for VLFeat's scale space
  // (6 Gaussian, 5 DoG, 10 gradient levels and a buffer, floats).
  const double bytes = 4.0 * width * height + 9.0 * detect_w * detect_h +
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

std::unique_ptr<FeatureExtractor> FeatureExtractor::Create(
    const SiftExtractionOptions& options) {
  options.Check();
  return ComputeRegistry::Default()
      .Create<FeatureExtractor, SiftExtractionOptions>(
          options.compute, "SIFT", options, [](const SiftExtractionOptions& o) {
            return std::make_unique<VlfeatSiftExtractor>(o);
          });
}

void FeatureExtractor::Extract(const cv::Mat& gray, FeatureKeypoints* keypoints,
                               FeatureDescriptors* descriptors) const {
  if (gray.type() != CV_8UC1) {
    throw std::invalid_argument("FeatureExtractor needs an 8-bit grey image");
  }
  const int max_side = std::max(gray.cols, gray.rows);
  if (max_side <= options_.max_image_size) {
    Detect(gray, keypoints, descriptors);
    return;
  }
  const double factor = static_cast<double>(options_.max_image_size) / max_side;
  const int width =
      std::max(1, static_cast<int>(std::round(gray.cols * factor)));
  const int height =
      std::max(1, static_cast<int>(std::round(gray.rows * factor)));
  cv::Mat small;
  cv::resize(gray, small, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  Detect(small, keypoints, descriptors);
  // Back to original pixels (corner-origin convention: plain scaling).
  const float sx = static_cast<float>(gray.cols) / width;
  const float sy = static_cast<float>(gray.rows) / height;
  for (FeatureKeypoint& k : *keypoints) {
    k.x *= sx;
    k.y *= sy;
    k.a11 *= sx;
    k.a12 *= sx;
    k.a21 *= sy;
    k.a22 *= sy;
  }
}

cv::Mat ReadGreyImage(const std::string& path) {
  const cv::Mat color =
      cv::imread(path, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
  if (color.empty()) return {};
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

FeatureDescriptors DescriptorsToBytes(const Eigen::MatrixXf& raw,
                                      bool root_sift) {
  FeatureDescriptors out(raw.rows(), 128);
  for (Eigen::Index r = 0; r < raw.rows(); ++r) {
    Eigen::Matrix<float, 1, 128> d = raw.row(r);
    if (root_sift) {
      const float l1 = d.lpNorm<1>();
      if (l1 > 0) d /= l1;
      d = d.array().sqrt();
    } else {
      const float l2 = d.norm();
      if (l2 > 0) d /= l2;
    }
    for (int c = 0; c < 128; ++c) {
      out(r, c) =
          static_cast<uint8_t>(std::min(255.0f, std::round(512.0f * d[c])));
    }
  }
  return out;
}

}  // namespace obsfm
