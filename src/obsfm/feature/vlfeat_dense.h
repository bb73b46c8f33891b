#pragma once

#include <climits>
#include <cstdint>

extern "C" {
#include <vl/sift.h>
}

namespace obsfm {

// The stages of VLFeat's SIFT that visit every pixel or every window sample
// (the Gaussian scale space, the DoG and its extrema, the gradients, the
// orientations and descriptors), as vectorised
// loops chosen at run time (AVX-512, AVX2, baseline), writing what
// vl/sift.c 0.9.21 writes bit for bit: each value is computed with VLFeat's
// operations, in its order and its precision (float or double), only many
// pixels at once.

// vl_sift_process_first_octave: the first octave's Gaussian levels of
// `image` (f->width x f->height floats), those above `last_level` left
// unbuilt when it is below s_max (for a base that needs only the lower
// ones). Returns VL_ERR_OK or VL_ERR_EOF.
int ProcessFirstOctave(VlSiftFilt* f, const float* image,
                       int last_level = INT_MAX);

// vl_sift_process_next_octave.
int ProcessNextOctave(VlSiftFilt* f);

// vl_sift_detect: the DoG of the current octave and its refined extrema
// in f->keys, the same list in the same order.
void Detect(VlSiftFilt* f);

// VLFeat's update_gradient: the current octave's gradient magnitudes and
// angles, levels s_min + 1 .. s_max - 2, into f->grad (VLFeat's own calls
// then find them up to date). False, with nothing written, for octaves
// below VLFeat's minimum size (2 x 2), which are left to VLFeat's calls.
bool UpdateGradient(VlSiftFilt* f);

// vl_sift_calc_keypoint_orientations: up to 4 angles of keypoint k of the
// current octave; returns how many.
int CalcKeypointOrientations(VlSiftFilt* f, double angles[4],
                             const VlSiftKeypoint* k);

// vl_sift_calc_keypoint_descriptor: the 128 floats of keypoint k of the
// current octave at orientation angle0 (left untouched where VLFeat leaves
// them: keypoints on the last row or column, or on other levels).
void CalcKeypointDescriptor(VlSiftFilt* f, float* descriptor,
                            const VlSiftKeypoint* k, double angle0);

// The same for `count` keypoints and angles at once (faster: two
// histograms are filled side by side), into descriptors[i].
void CalcKeypointDescriptors(VlSiftFilt* f, int count,
                             const VlSiftKeypoint* const* keypoints,
                             const double* angles, float* const* descriptors);

// COLMAP's 128 bytes (UBC order) of a VLFeat descriptor: the values of
// obsfm_sift_quantize (shaders/include/sift_numerics.h, which the GPU
// kernels run), the norm summed in the same order, then every value on its
// own, vectorised.
void QuantizeDescriptor(const float* descriptor, bool root_sift,
                        uint8_t* bytes);

}  // namespace obsfm
