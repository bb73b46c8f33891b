// The vectorised stages against VLFeat's own calls on the same filter
// state: every Gaussian and DoG level, keypoint, gradient, orientation and
// descriptor equal bit for bit.
#include "obsfm/feature/vlfeat_dense.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "obsfm/feature/sift.h"
#include "obsfm/feature/sift_plan.h"
#include "sift_numerics.h"  // shaders/include: the kernels' quantiser

namespace obsfm {
namespace {

using Filter = std::unique_ptr<VlSiftFilt, void (*)(VlSiftFilt*)>;

Filter NewFilter(const cv::Mat& image, int first_octave) {
  Filter f(vl_sift_new(image.cols, image.rows, 4, 3, first_octave),
           &vl_sift_delete);
  vl_sift_set_peak_thresh(f.get(), 0.02 / 3);
  vl_sift_set_edge_thresh(f.get(), 10.0);
  return f;
}

cv::Mat FloatImage(const cv::Mat& grey) {
  std::vector<float> table = SiftPixelTable();
  cv::Mat image;
  cv::LUT(grey, cv::Mat(1, 256, CV_32F, table.data()), image);
  return image;
}

cv::Mat BrightonImage() {
  return ReadGreyImage(std::string(OBSFM_TEST_DATA_DIR) +
                       "/brighton_beach/images/DJI_0019.JPG");
}

// Noise with structure at several scales, of a size no block divides.
cv::Mat OddSizedImage(int width, int height) {
  cv::Mat grey(height, width, CV_8UC1);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> noise(0, 40);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double v =
          120 + 60 * std::sin(x * 0.21) * std::cos(y * 0.13) + noise(rng);
      grey.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(v);
    }
  }
  return grey;
}

size_t LevelFloats(const VlSiftFilt* f) {
  return static_cast<size_t>(f->octave_width) * f->octave_height *
         (f->s_max - f->s_min + 1);
}

int CountDifferent(const float* a, const float* b, size_t n) {
  int different = 0;
  for (size_t i = 0; i < n; ++i) {
    different += std::memcmp(a + i, b + i, sizeof(float)) != 0;
  }
  return different;
}

struct Counts {
  int octaves = 0, keypoints = 0, descriptors = 0, skipped = 0;
};

// Both filters through every octave; ours gets the vectorised stages,
// `ref` VLFeat's; keypoints come from VLFeat's detection on `ref`.
Counts CompareAllOctaves(const cv::Mat& grey, int first_octave,
                         const std::vector<double>& extra_angles) {
  const cv::Mat image = FloatImage(grey);
  Filter ref = NewFilter(image, first_octave);
  Filter ours = NewFilter(image, first_octave);
  Counts counts;
  for (bool first = true;; first = false) {
    const int status_ref =
        first ? vl_sift_process_first_octave(ref.get(), image.ptr<float>())
              : vl_sift_process_next_octave(ref.get());
    const int status_ours =
        first ? ProcessFirstOctave(ours.get(), image.ptr<float>())
              : ProcessNextOctave(ours.get());
    EXPECT_EQ(status_ours, status_ref);
    if (status_ref != VL_ERR_OK) break;
    ++counts.octaves;
    SCOPED_TRACE("octave " + std::to_string(ref->o_cur));
    if (ours->octave_width != ref->octave_width ||
        ours->octave_height != ref->octave_height) {
      ADD_FAILURE() << "octave sizes differ";
      return counts;
    }
    EXPECT_EQ(CountDifferent(ours->octave, ref->octave, LevelFloats(ref.get())),
              0);
    vl_sift_detect(ref.get());
    Detect(ours.get());
    const VlSiftKeypoint* keys = vl_sift_get_keypoints(ref.get());
    const int n = vl_sift_get_nkeypoints(ref.get());
    EXPECT_EQ(ours->nkeys, n);
    EXPECT_EQ(
        CountDifferent(ours->dog, ref->dog, LevelFloats(ref.get()) / 6 * 5), 0);
    if (ours->nkeys == n && n > 0) {
      EXPECT_EQ(std::memcmp(ours->keys, keys, sizeof(VlSiftKeypoint) * n), 0);
    }
    counts.keypoints += n;
    if (n == 0) continue;
    // VLFeat's update_gradient runs inside its orientation call.
    double angles[4];
    vl_sift_calc_keypoint_orientations(ref.get(), angles, &keys[0]);
    UpdateGradient(ours.get());
    const size_t grad_floats = 2 * static_cast<size_t>(ref->octave_width) *
                               ref->octave_height *
                               (ref->s_max - ref->s_min - 2);
    EXPECT_EQ(CountDifferent(ours->grad, ref->grad, grad_floats), 0);
    // Orientations one by one; descriptors one by one and as one batch.
    std::vector<const VlSiftKeypoint*> batch_keys;
    std::vector<double> batch_angles;
    std::vector<std::vector<float>> expected_all;
    for (int i = 0; i < n; ++i) {
      const int found =
          vl_sift_calc_keypoint_orientations(ref.get(), angles, &keys[i]);
      double our_angles[4] = {9, 9, 9, 9};
      EXPECT_EQ(CalcKeypointOrientations(ours.get(), our_angles, &keys[i]),
                found);
      for (int a = 0; a < found; ++a) {
        if (std::memcmp(&our_angles[a], &angles[a], sizeof(double)) != 0) {
          ADD_FAILURE() << "keypoint " << i << " orientation " << a << ": "
                        << our_angles[a] << " against " << angles[a];
          return counts;
        }
      }
      std::vector<double> tried(angles, angles + found);
      tried.insert(tried.end(), extra_angles.begin(), extra_angles.end());
      for (double angle : tried) {
        std::vector<float> expected(128, -1.0f), actual(128, -1.0f);
        vl_sift_calc_keypoint_descriptor(ref.get(), expected.data(), &keys[i],
                                         angle);
        CalcKeypointDescriptor(ours.get(), actual.data(), &keys[i], angle);
        if (expected[0] == -1.0f) ++counts.skipped;
        ++counts.descriptors;
        if (CountDifferent(actual.data(), expected.data(), 128) != 0) {
          ADD_FAILURE() << "keypoint " << i << " at (" << keys[i].x << ", "
                        << keys[i].y << ") angle " << angle;
          return counts;
        }
        batch_keys.push_back(&keys[i]);
        batch_angles.push_back(angle);
        expected_all.push_back(expected);
      }
    }
    std::vector<float> batch(128 * batch_keys.size(), -1.0f);
    std::vector<float*> slots;
    for (size_t j = 0; j < batch_keys.size(); ++j) {
      slots.push_back(&batch[128 * j]);
    }
    CalcKeypointDescriptors(ours.get(), static_cast<int>(slots.size()),
                            batch_keys.data(), batch_angles.data(),
                            slots.data());
    for (size_t j = 0; j < slots.size(); ++j) {
      if (CountDifferent(slots[j], expected_all[j].data(), 128) != 0) {
        ADD_FAILURE() << "batch descriptor " << j;
        return counts;
      }
    }
  }
  return counts;
}

TEST(VlfeatDense, EqualsVlfeatOnARealImageForEachFirstOctave) {
  const cv::Mat grey = BrightonImage();
  for (int first_octave : {-1, 0, 1}) {
    SCOPED_TRACE("first octave " + std::to_string(first_octave));
    const Counts counts = CompareAllOctaves(grey, first_octave, {});
    EXPECT_EQ(counts.octaves, 4);
    EXPECT_GT(counts.descriptors, first_octave == -1 ? 1000 : 100);
  }
}

TEST(VlfeatDense, EqualsVlfeatOnOddSizesAndAnglesBeyondOneTurn) {
  // Widths and heights no vector block divides, octaves down to a few
  // pixels, and angles whose differences need several steps of
  // vl_mod_2pi_f (the exact fallback).
  for (const cv::Size size : {cv::Size(97, 61), cv::Size(203, 130)}) {
    SCOPED_TRACE(std::to_string(size.width) + "x" +
                 std::to_string(size.height));
    const Counts counts =
        CompareAllOctaves(OddSizedImage(size.width, size.height), -1,
                          {-7.5, 0.0, 6.2831853, 13.0});
    EXPECT_EQ(counts.octaves, 4);
    EXPECT_GT(counts.descriptors, 20);
    EXPECT_LT(counts.skipped, counts.descriptors);
  }
}

TEST(VlfeatDense, QuantiserGivesTheKernelsBytes) {
  // Random descriptors as VLFeat leaves them (normalised, clamped at 0.2),
  // all zero, and values on the rounding boundary, against the kernels'
  // quantiser run as C++.
  std::mt19937 rng(11);
  std::exponential_distribution<float> e(8);
  std::vector<std::vector<float>> cases;
  for (int n = 0; n < 500; ++n) {
    std::vector<float> d(128);
    for (float& v : d) v = std::min(0.2f, e(rng));
    if (n % 50 == 0) std::fill(d.begin(), d.begin() + 64, 0.0f);
    cases.push_back(d);
  }
  cases.push_back(std::vector<float>(128, 0.0f));
  // RootSIFT on the boundary: d_i = (2i + 1)^2 / 2^20 and an L1 norm of
  // exactly 1, so that 512 sqrt(d_i) = i + 1/2 (all of it exact in float).
  std::vector<float> half(128, 0.0f);
  int sum = 0;
  for (int i = 0; i < 90; ++i) {
    half[i] = static_cast<float>((2 * i + 1) * (2 * i + 1)) / (1 << 20);
    sum += (2 * i + 1) * (2 * i + 1);
  }
  half[90] = static_cast<float>((1 << 20) - sum) / (1 << 20);
  cases.push_back(half);
  uint8_t rounded[128];
  QuantizeDescriptor(half.data(), true, rounded);
  EXPECT_EQ(rounded[0], 1);            // 0.5 rounds away from 0
  EXPECT_EQ(rounded[(8 - 7) % 8], 8);  // bin 7 of cell 0: 7.5
  size_t compared = 0;
  for (const bool root : {true, false}) {
    for (const std::vector<float>& d : cases) {
      std::vector<float> copy = d;
      uint words[OBSFM_SIFT_DESCRIPTOR_WORDS];
      obsfm_sift_quantize(copy.data(), root, words);
      const SiftDescriptorBytes expected = UnpackSiftDescriptor(words);
      uint8_t bytes[128];
      QuantizeDescriptor(d.data(), root, bytes);
      for (int k = 0; k < 128; ++k) {
        ASSERT_EQ(bytes[k], expected[k])
            << "byte " << k << (root ? " RootSIFT" : " L2");
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 2u * 502 * 128);
}

}  // namespace
}  // namespace obsfm
