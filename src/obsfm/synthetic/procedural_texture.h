#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace obsfm {

// Band-limited procedural textures for the synthetic renderer. Every texture
// is a function of surface coordinates in metres, so all views of a point see
// the same texture; `footprint_m` (the size of one pixel on the surface) drops
// the octaves a camera cannot resolve, as the optics of a real camera would,
// so that near and far views of a surface are consistent and free of
// aliasing (SIFT then finds the same blobs in both).

// Lattice value noise in [-1, 1], C2-smooth (quintic fade).
float ValueNoise(double x, double y, uint32_t seed);

// Sum of value-noise octaves from `wavelength_m` down to what the footprint
// resolves; octave amplitude falls by `gain` per halving. The result has the
// same scale for every footprint (unresolved octaves count as their mean 0),
// in about [-1, 1].
float BandLimitedNoise(double x, double y, double wavelength_m,
                       double footprint_m, uint32_t seed, float gain = 0.62f,
                       int max_octaves = 12);

// Scattered round blobs (bushes, stones, marks): at most one per square
// cell of `cell_m`, radius up to 0.4 cell, signed contrast in [-1, 1]; a
// blob under the footprint fades to its mean contribution.
float Speckles(double x, double y, double cell_m, double footprint_m,
               uint32_t seed);

// A 32-bit hash of integers (for per-object random choices).
uint32_t HashInts(int64_t a, int64_t b, uint32_t seed);
// The hash mapped to [0, 1).
float HashUnit(int64_t a, int64_t b, uint32_t seed);

// Surface albedos, linear RGB in [0, 1].
// Open ground: fields of varying colour with fine texture.
Eigen::Vector3f GroundAlbedo(double x, double y, double footprint_m,
                             uint32_t seed);
// A facade: wall texture plus floors of windows of varying brightness. (u, z)
// are metres along the wall and height; `building` picks colours.
Eigen::Vector3f FacadeAlbedo(double u, double z, double footprint_m,
                             int building, uint32_t seed);
// A flat roof with fixtures.
Eigen::Vector3f RoofAlbedo(double x, double y, double footprint_m, int building,
                           uint32_t seed);

}  // namespace obsfm
