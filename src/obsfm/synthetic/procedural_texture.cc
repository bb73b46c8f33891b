#include "obsfm/synthetic/procedural_texture.h"

#include <algorithm>
#include <cmath>

namespace obsfm {
namespace {

inline uint32_t Mix(uint32_t h) {
  // Murmur3 finaliser: cheap and well distributed.
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}

inline float LatticeValue(int64_t ix, int64_t iy, uint32_t seed) {
  const uint32_t h = HashInts(ix, iy, seed);
  return static_cast<float>(h) * (2.0f / 4294967295.0f) - 1.0f;
}

inline double Fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }

inline float Smoothstep(float a, float b, float x) {
  const float t = std::clamp((x - a) / (b - a), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}

// How much of a feature of this size a pixel footprint still resolves: 1 for
// features over 4 pixels, fading to 0 at 2 pixels (the Nyquist limit).
inline float Resolved(double feature_m, double footprint_m) {
  return static_cast<float>(
      std::clamp((feature_m / footprint_m - 2.0) / 2.0, 0.0, 1.0));
}

}  // namespace

uint32_t HashInts(int64_t a, int64_t b, uint32_t seed) {
  uint32_t h = Mix(static_cast<uint32_t>(a) * 0x9e3779b1u ^ seed);
  h = Mix(h ^ (static_cast<uint32_t>(b) * 0x7feb352du));
  h = Mix(h ^ static_cast<uint32_t>(a >> 32) ^
          (static_cast<uint32_t>(b >> 32) << 7));
  return h;
}

float HashUnit(int64_t a, int64_t b, uint32_t seed) {
  return static_cast<float>(HashInts(a, b, seed) >> 8) * (1.0f / 16777216.0f);
}

float ValueNoise(double x, double y, uint32_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const double tx = Fade(x - fx), ty = Fade(y - fy);
  const float v00 = LatticeValue(ix, iy, seed);
  const float v10 = LatticeValue(ix + 1, iy, seed);
  const float v01 = LatticeValue(ix, iy + 1, seed);
  const float v11 = LatticeValue(ix + 1, iy + 1, seed);
  const double a = v00 + (v10 - v00) * tx;
  const double b = v01 + (v11 - v01) * tx;
  return static_cast<float>(a + (b - a) * ty);
}

float BandLimitedNoise(double x, double y, double wavelength_m,
                       double footprint_m, uint32_t seed, float gain,
                       int max_octaves) {
  float sum = 0.0f, norm = 0.0f, amplitude = 1.0f;
  double wavelength = wavelength_m;
  for (int octave = 0; octave < max_octaves; ++octave) {
    norm += amplitude;
    // A lattice cell is the noise's feature size.
    const float weight = Resolved(wavelength, footprint_m);
    if (weight > 0.0f) {
      // Each octave shifted so that lattice lines do not line up.
      sum += weight * amplitude *
             ValueNoise(x / wavelength + 0.37 * octave,
                        y / wavelength - 0.71 * octave, seed + 101u * octave);
    }
    wavelength *= 0.5;
    amplitude *= gain;
  }
  return norm > 0 ? 1.6f * sum / norm : 0.0f;
}

float Speckles(double x, double y, double cell_m, double footprint_m,
               uint32_t seed) {
  const double fx = std::floor(x / cell_m), fy = std::floor(y / cell_m);
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const uint32_t h = HashInts(ix, iy, seed);
  if ((h & 3u) == 0) return 0.0f;  // a quarter of the cells are empty
  const double radius = cell_m * (0.12 + 0.28 * HashUnit(ix, iy, seed + 1));
  const double cx = (fx + radius / cell_m +
                     (1 - 2 * radius / cell_m) * HashUnit(ix, iy, seed + 2)) *
                    cell_m;
  const double cy = (fy + radius / cell_m +
                     (1 - 2 * radius / cell_m) * HashUnit(ix, iy, seed + 3)) *
                    cell_m;
  const float contrast = (h & 4u) ? 1.0f : -1.0f;
  const float strength = 0.5f + 0.5f * HashUnit(ix, iy, seed + 4);
  const double d2 =
      ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (radius * radius);
  const float profile = d2 < 1.0 ? static_cast<float>((1 - d2) * (1 - d2)) : 0;
  // Mean of the profile over the cell: pi r^2 / 3 / cell^2.
  const float mean =
      static_cast<float>(M_PI * radius * radius / 3.0 / (cell_m * cell_m));
  const float resolved = Resolved(2 * radius, footprint_m);
  return contrast * strength * (resolved * profile + (1 - resolved) * mean);
}

Eigen::Vector3f GroundAlbedo(double x, double y, double footprint_m,
                             uint32_t seed) {
  // Fields: a low-frequency choice between grass, crop and soil colours.
  const float field = ValueNoise(x / 90.0, y / 90.0, seed ^ 0x51u);
  const float wet = ValueNoise(x / 37.0, y / 37.0, seed ^ 0x52u);
  const Eigen::Vector3f grass(0.20f, 0.36f, 0.14f);
  const Eigen::Vector3f crop(0.45f, 0.42f, 0.20f);
  const Eigen::Vector3f soil(0.42f, 0.30f, 0.21f);
  Eigen::Vector3f base =
      grass + (crop - grass) * Smoothstep(-0.2f, 0.3f, field);
  base += (soil - base) * Smoothstep(0.1f, 0.6f, wet);
  // Rich fine texture for SIFT: blobs from 24 m down to what is resolved.
  const float detail = BandLimitedNoise(x, y, 16.0, footprint_m, seed, 0.8f);
  const float spots = Speckles(x, y, 5.0, footprint_m, seed ^ 0x5au) +
                      0.8f * Speckles(x, y, 2.2, footprint_m, seed ^ 0x5bu);
  const float shade =
      std::clamp(0.75f + 0.5f * detail + 0.45f * spots, 0.12f, 1.7f);
  return (base * shade).cwiseMin(1.0f);
}

Eigen::Vector3f FacadeAlbedo(double u, double z, double footprint_m,
                             int building, uint32_t seed) {
  const float hue = HashUnit(building, 1, seed);
  const Eigen::Vector3f plaster(0.55f + 0.3f * hue, 0.50f + 0.2f * hue,
                                0.42f + 0.1f * (1 - hue));
  const float grain = BandLimitedNoise(u, z, 6.0, footprint_m,
                                       seed ^ static_cast<uint32_t>(building));
  Eigen::Vector3f albedo = plaster * (0.8f + 0.35f * grain);
  // Windows: 3 m wide bays, 3.2 m floors, the first floor from 1 m.
  constexpr double kBay = 3.0, kFloor = 3.2;
  const double fu = u / kBay, fz = (z - 1.0) / kFloor;
  const double cu = std::floor(fu), cz = std::floor(fz);
  const double su = fu - cu, sz = fz - cz;
  const float visible = Resolved(0.5 * kBay, footprint_m);
  if (visible > 0.0f && fz >= 0.0) {
    // Window of 1.4 x 1.6 m; brightness per window (curtains, lights).
    const bool inside = su > 0.27 && su < 0.73 && sz > 0.25 && sz < 0.75;
    const float pane =
        0.08f + 0.55f * HashUnit(static_cast<int64_t>(cu) * 131 + building,
                                 static_cast<int64_t>(cz), seed ^ 0xabu);
    const float mean_window = 0.2f * (0.08f + 0.275f);  // area x mean pane
    const float target = inside ? pane : 1.0f;
    // Fade to the mean wall brightness where windows are not resolved.
    const float unresolved = 1.0f - 0.8f + mean_window;
    const float factor = visible * target + (1.0f - visible) * unresolved;
    albedo *= factor;
  }
  return albedo.cwiseMin(1.0f);
}

Eigen::Vector3f RoofAlbedo(double x, double y, double footprint_m, int building,
                           uint32_t seed) {
  const float hue = HashUnit(building, 2, seed);
  const Eigen::Vector3f tar(0.30f + 0.35f * hue, 0.28f + 0.15f * hue,
                            0.27f + 0.1f * hue);
  const float detail =
      BandLimitedNoise(x, y, 8.0, footprint_m, seed ^ 0x77u ^ building, 0.72f);
  const float spots = Speckles(x, y, 3.0, footprint_m, seed ^ 0x5cu ^ building);
  return (tar * std::clamp(0.8f + 0.5f * detail + 0.4f * spots, 0.2f, 1.7f))
      .cwiseMin(1.0f);
}

}  // namespace obsfm
