#include "core/net/render_kernel.h"

#include <math.h>

namespace devo::net::detail {

void RenderPixelsScalar(const RenderPixelsArgs& a) {
  const int64_t k = a.planes;
  for (int64_t i = 0; i < a.count; ++i) {
    const float* s = a.sigma + i * k;
    const float ray = a.ray[i];
    double t = 1.0, wsum = 0.0, wz = 0.0, wzz = 0.0;
    for (int64_t j = 0; j < k; ++j) {
      const double alpha = -static_cast<double>(expm1f(-(a.gap[j] * ray) * s[j]));
      const double w = t * alpha;
      const double z = a.depth_m[j];
      wsum += w;
      wz += w * z;
      wzz += w * z * z;
      t -= w;
    }
    const double n = wsum > 1e-5 ? wsum : 1e-5;
    const double mean = wz / n;
    // sum w (z - mean)^2 = sum w z^2 - 2 mean sum w z + mean^2 sum w (double: depths of at
    // most a few hundred metres leave ~1e-12 m^2 of rounding)
    const double var = (wzz - 2.0 * mean * wz + mean * mean * wsum) / n;
    a.depth_out[i] = static_cast<float>(a.normalise ? wz / (wsum + 1e-5) : wz);
    a.uncertainty_out[i] = static_cast<float>(sqrt(var > 1e-12 ? var : 1e-12));
  }
}

#if !defined(DEVO_RENDER_AVX2)
void RenderPixelsAvx2(const RenderPixelsArgs& a) { RenderPixelsScalar(a); }
bool Avx2Available() { return false; }
#else
bool Avx2Available() {
  static const bool available = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return available;
}
#endif

}  // namespace devo::net::detail
