// Deterministic procedural noise for the synthetic world's textures: a hashed value-noise
// lattice with quintic interpolation, and band-limited fractal sums that drop the octaves a
// pixel cannot resolve (so textures do not alias and photometric warping stays exact).
#pragma once

#include <cstdint>

namespace devo::synth {

/// Hash of integer lattice coordinates and a seed to [0, 1).
float Hash01(int64_t x, int64_t y, uint64_t seed);

/// Smooth value noise in [0, 1] at (x, y) (lattice spacing 1).
float ValueNoise(double x, double y, uint64_t seed);

/// Weight of a pattern of period `period_m` seen with pixel footprint `footprint_m`:
/// 0 when the period covers under 1.5 pixels, 1 above 4 pixels, smooth in between.
float DetailWeight(double period_m, double footprint_m);

/// Band-limited fractal noise, zero mean, roughly in [-0.5, 0.5]: `octaves` octaves from
/// period `coarsest_m` down, each halving period and amplitude, each faded by DetailWeight.
float FractalNoise(double x_m, double y_m, double coarsest_m, int octaves, double footprint_m,
                   uint64_t seed);

/// Smooth step from 0 at `edge0` to 1 at `edge1`.
float SmoothStep(double edge0, double edge1, double x);

}  // namespace devo::synth
