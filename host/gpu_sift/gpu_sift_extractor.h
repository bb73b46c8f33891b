#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "host/kernel_device.h"
#include "obsfm/feature/sift.h"

namespace obsfm::gpu {

// SIFT on a KernelDevice (Vulkan or OpenCL): the same tiles, levels,
// numerics and order as the CPU path (feature/sift_plan.h,
// shaders/include/sift_numerics.h), everything from the 8-bit image to the
// descriptor bytes on the device. Throws std::invalid_argument for options
// it does not implement (first_octave other than -1 or 0). An image whose
// device work fails is redone on the CPU path with one warning.
std::unique_ptr<FeatureExtractor> CreateGpuSiftExtractor(
    std::unique_ptr<KernelDevice> device, const SiftExtractionOptions& options);

// Whether the GPU SIFT implements these options (CreateGpuSiftExtractor
// refuses the others).
bool GpuSiftImplements(const SiftExtractionOptions& options);

// The first octave of an image as the device builds it, whole (no tiles):
// what the parity tests hold against VLFeat's own buffers.
struct SiftFirstOctave {
  std::vector<cv::Mat> gauss;  // levels s = -1 .. S + 1 (CV_32F)
  std::vector<cv::Mat> dog;    // levels s = -1 .. S
  std::vector<cv::Mat> grad;   // levels s = 0 .. S - 1: magnitude, angle
  // Extrema in VLFeat's scan order, as (s, y, x).
  std::vector<cv::Vec3i> candidates;
};
// `extractor` from CreateGpuSiftExtractor (else std::invalid_argument).
SiftFirstOctave BuildFirstOctave(const FeatureExtractor& extractor,
                                 const cv::Mat& gray);

// VLFeat's fast_expn table as the kernels take it (a buffer of
// OBSFM_SIFT_EXPN_TABLE_SIZE floats).
std::vector<float> SiftExpnTable();

// The device of a GPU extractor (its kernel profile and buffer bytes), or
// nullptr for any other extractor.
KernelDevice* GpuSiftDevice(const FeatureExtractor& extractor);

}  // namespace obsfm::gpu
