// The per-pixel loop of DevNet's volume rendering at inference (RenderDepthInference), kept
// free of LibTorch so that its vector form can be compiled for AVX2 alone: a translation unit
// built with -mavx2 must not instantiate inline code that others share.
#pragma once

#include <cstdint>

namespace devo::net::detail {

/// `count` pixels of one image whose K densities are adjacent (channels-last). For each pixel
/// p: x_k = (gap_k ray_p) sigma_pk in float, alpha_k = -expm1(-x_k), w_k = T_k alpha_k with
/// T_k the running product of 1 - alpha (double), depth = sum w z / (sum w + 1e-5) (or sum w z
/// when !normalise), uncertainty = sqrt(max(sum w (z - mean)^2 / n, 1e-12)) with
/// n = max(sum w, 1e-5) and mean = sum w z / n.
struct RenderPixelsArgs {
  const float* sigma = nullptr;     ///< [count, planes]
  const float* gap = nullptr;       ///< [planes] interval to the next plane (last: the far one)
  const double* depth_m = nullptr;  ///< [planes] plane depths
  const float* ray = nullptr;       ///< [count] |K^-1 (u, v, 1)|
  int64_t planes = 0;
  int64_t count = 0;
  bool normalise = true;
  float* depth_out = nullptr;        ///< [count]
  float* uncertainty_out = nullptr;  ///< [count]
};

/// Portable form: one pixel at a time, libm's expm1f.
void RenderPixelsScalar(const RenderPixelsArgs& args);

/// AVX2 + FMA form: eight pixels at a time (SLEEF's vector expm1, sums in double). Gives what
/// the scalar form gives to rounding (tested). Call only when Avx2Available().
void RenderPixelsAvx2(const RenderPixelsArgs& args);

/// True when this build has the AVX2 form and the CPU runs it.
bool Avx2Available();

}  // namespace devo::net::detail
