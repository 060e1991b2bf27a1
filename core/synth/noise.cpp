#include "core/synth/noise.h"

#include <algorithm>
#include <cmath>

namespace devo::synth {
namespace {

uint64_t Mix(uint64_t z) {  // splitmix64 finaliser
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double Quintic(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

}  // namespace

float Hash01(int64_t x, int64_t y, uint64_t seed) {
  const uint64_t h = Mix(Mix(static_cast<uint64_t>(x) ^ Mix(seed)) ^ static_cast<uint64_t>(y));
  return static_cast<float>(h >> 40) * (1.0f / 16777216.0f);
}

float ValueNoise(double x, double y, uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const double tx = Quintic(x - fx), ty = Quintic(y - fy);
  const double a = Hash01(ix, iy, seed), b = Hash01(ix + 1, iy, seed);
  const double c = Hash01(ix, iy + 1, seed), d = Hash01(ix + 1, iy + 1, seed);
  return static_cast<float>((a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty);
}

float SmoothStep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return static_cast<float>(t * t * (3.0 - 2.0 * t));
}

float DetailWeight(double period_m, double footprint_m) {
  return SmoothStep(2.0, 5.0, period_m / std::max(footprint_m, 1e-9));
}

float FractalNoise(double x_m, double y_m, double coarsest_m, int octaves, double footprint_m,
                   uint64_t seed) {
  double sum = 0.0, amplitude = 1.0, period = coarsest_m;
  for (int k = 0; k < octaves; ++k) {
    const float w = DetailWeight(period, footprint_m);
    if (w <= 0.0f) break;  // finer octaves are weaker still
    sum +=
        amplitude * w *
        (ValueNoise(x_m / period, y_m / period, seed + 7919ULL * static_cast<uint64_t>(k)) - 0.5);
    amplitude *= 0.5;
    period *= 0.5;
  }
  return static_cast<float>(sum);
}

}  // namespace devo::synth
