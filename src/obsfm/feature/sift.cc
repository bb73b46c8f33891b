#include "obsfm/feature/sift.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

extern "C" {
#include <vl/sift.h>
}

namespace obsfm {
namespace {

// VLFeat orders the 8 orientation bins of each spatial cell the other way
// round from Lowe's (UBC) layout, which SiftGPU and COLMAP use; COLMAP's
// database holds the UBC layout.
FeatureDescriptors VlfeatToUbcDescriptors(const FeatureDescriptors& vlfeat) {
  static constexpr int kBin[8] = {0, 7, 6, 5, 4, 3, 2, 1};
  FeatureDescriptors ubc(vlfeat.rows(), 128);
  for (Eigen::Index r = 0; r < vlfeat.rows(); ++r) {
    for (int cell = 0; cell < 16; ++cell) {
      for (int b = 0; b < 8; ++b)
        ubc(r, 8 * cell + kBin[b]) = vlfeat(r, 8 * cell + b);
    }
  }
  return ubc;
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
  std::unique_ptr<VlSiftFilt, void (*)(VlSiftFilt*)> sift(
      vl_sift_new(gray.cols, gray.rows, options_.num_octaves,
                  options_.octave_resolution, options_.first_octave),
      &vl_sift_delete);
  if (!sift) throw std::bad_alloc();
  vl_sift_set_peak_thresh(sift.get(), options_.peak_threshold);
  vl_sift_set_edge_thresh(sift.get(), options_.edge_threshold);

  // Features per DoG level, coarse levels last.
  struct Level {
    int detected = 0;  // before extra orientations
    FeatureKeypoints keypoints;
    std::vector<Eigen::Matrix<float, 1, 128>> descriptors;
  };
  std::vector<Level> levels;
  cv::Mat image;
  gray.convertTo(image, CV_32F, 1.0 / 255.0);
  if (!image.isContinuous()) image = image.clone();

  bool first = true;
  while (true) {
    const int status =
        first ? vl_sift_process_first_octave(sift.get(), image.ptr<float>())
              : vl_sift_process_next_octave(sift.get());
    first = false;
    if (status != VL_ERR_OK) break;
    vl_sift_detect(sift.get());
    const VlSiftKeypoint* detected = vl_sift_get_keypoints(sift.get());
    const int count = vl_sift_get_nkeypoints(sift.get());
    int previous_level = INT32_MIN;
    for (int i = 0; i < count; ++i) {
      const VlSiftKeypoint& k = detected[i];
      if (k.is != previous_level) {
        levels.emplace_back();
        previous_level = k.is;
      }
      Level& level = levels.back();
      ++level.detected;
      double angles[4] = {0, 0, 0, 0};
      const int orientations =
          options_.upright
              ? 1
              : vl_sift_calc_keypoint_orientations(sift.get(), angles, &k);
      for (int o = 0; o < std::min(orientations, options_.max_num_orientations);
           ++o) {
        // VLFeat puts pixel centres at integers; COLMAP at +0.5.
        level.keypoints.push_back(FeatureKeypoint::FromScaleOrientation(
            k.x + 0.5f, k.y + 0.5f, k.sigma, static_cast<float>(angles[o])));
        Eigen::Matrix<float, 1, 128> d;
        vl_sift_calc_keypoint_descriptor(sift.get(), d.data(), &k, angles[o]);
        level.descriptors.push_back(d);
      }
    }
  }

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
  Eigen::MatrixXf raw(kept, 128);
  keypoints->reserve(kept);
  size_t row = 0;
  for (size_t i = first_kept; i < levels.size(); ++i) {
    for (size_t k = 0; k < levels[i].keypoints.size(); ++k) {
      keypoints->push_back(levels[i].keypoints[k]);
      raw.row(row++) = levels[i].descriptors[k];
    }
  }
  *descriptors = DescriptorsToBytes(raw, options_.root_sift);
  *descriptors = VlfeatToUbcDescriptors(*descriptors);
}

}  // namespace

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
}

std::unique_ptr<FeatureExtractor> FeatureExtractor::Create(
    const SiftExtractionOptions& options) {
  options.Check();
  ResolveBackend(options.backend, "SIFT");  // only the CPU so far
  return std::make_unique<VlfeatSiftExtractor>(options);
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
