// RenderPixelsAvx2, built with -mavx2 -mfma (and only when the build has SLEEF): C headers
// and intrinsics only, so that no inline function shared with other translation units is
// compiled here for AVX2.
#include "core/net/render_kernel.h"

#include <immintrin.h>
#include <math.h>
#include <sleef.h>

namespace devo::net::detail {
namespace {

constexpr int64_t kMaxPlanes = 128;  // planes the vector loop takes (more: the scalar loop)

// 8 x 8 transpose: r[p][q] becomes r[q][p].
inline void Transpose8(__m256 r[8]) {
  const __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpackhi_ps(r[0], r[1]);
  const __m256 t2 = _mm256_unpacklo_ps(r[2], r[3]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
  const __m256 t4 = _mm256_unpacklo_ps(r[4], r[5]), t5 = _mm256_unpackhi_ps(r[4], r[5]);
  const __m256 t6 = _mm256_unpacklo_ps(r[6], r[7]), t7 = _mm256_unpackhi_ps(r[6], r[7]);
  const __m256 u0 = _mm256_shuffle_ps(t0, t2, 0x44), u1 = _mm256_shuffle_ps(t0, t2, 0xEE);
  const __m256 u2 = _mm256_shuffle_ps(t1, t3, 0x44), u3 = _mm256_shuffle_ps(t1, t3, 0xEE);
  const __m256 u4 = _mm256_shuffle_ps(t4, t6, 0x44), u5 = _mm256_shuffle_ps(t4, t6, 0xEE);
  const __m256 u6 = _mm256_shuffle_ps(t5, t7, 0x44), u7 = _mm256_shuffle_ps(t5, t7, 0xEE);
  r[0] = _mm256_permute2f128_ps(u0, u4, 0x20);
  r[1] = _mm256_permute2f128_ps(u1, u5, 0x20);
  r[2] = _mm256_permute2f128_ps(u2, u6, 0x20);
  r[3] = _mm256_permute2f128_ps(u3, u7, 0x20);
  r[4] = _mm256_permute2f128_ps(u0, u4, 0x31);
  r[5] = _mm256_permute2f128_ps(u1, u5, 0x31);
  r[6] = _mm256_permute2f128_ps(u2, u6, 0x31);
  r[7] = _mm256_permute2f128_ps(u3, u7, 0x31);
}

// Depth and uncertainty of four pixels from their sums (as RenderPixelsScalar).
inline void Finish(__m256d wsum, __m256d wz, __m256d wzz, bool normalise, float* depth,
                   float* uncertainty) {
  const __m256d n = _mm256_max_pd(wsum, _mm256_set1_pd(1e-5));
  const __m256d mean = _mm256_div_pd(wz, n);
  // wzz - 2 mean wz + mean^2 wsum
  __m256d var = _mm256_fnmadd_pd(_mm256_mul_pd(_mm256_set1_pd(2.0), mean), wz, wzz);
  var = _mm256_fmadd_pd(_mm256_mul_pd(mean, mean), wsum, var);
  var = _mm256_max_pd(_mm256_div_pd(var, n), _mm256_set1_pd(1e-12));
  const __m256d d = normalise ? _mm256_div_pd(wz, _mm256_add_pd(wsum, _mm256_set1_pd(1e-5))) : wz;
  _mm_storeu_ps(depth, _mm256_cvtpd_ps(d));
  _mm_storeu_ps(uncertainty, _mm256_cvtpd_ps(_mm256_sqrt_pd(var)));
}

}  // namespace

void RenderPixelsAvx2(const RenderPixelsArgs& a) {
  constexpr int64_t kBlock = 16;  // pixels a block: four chains of four doubles
  const int64_t k = a.planes;
  const int kk = static_cast<int>(k);
  // Offsets of eight pixels' plane j from the first pixel's (channels-last: K apart).
  const __m256i offsets = _mm256_setr_epi32(0, kk, 2 * kk, 3 * kk, 4 * kk, 5 * kk, 6 * kk, 7 * kk);
  const __m256 zero = _mm256_setzero_ps();
  // -alpha of a block, plane-major: the expm1s first, all independent, then the compositing,
  // whose running product is the loop's one dependency chain.
  alignas(32) float minus_alpha[kMaxPlanes * kBlock];
  int64_t i = 0;
  for (; i + kBlock <= a.count && k <= kMaxPlanes; i += kBlock) {
    const float* s = a.sigma + i * k;
    const __m256 ray0 = _mm256_loadu_ps(a.ray + i);
    const __m256 ray1 = _mm256_loadu_ps(a.ray + i + 8);
    if (k % 8 == 0) {
      // Eight planes of eight pixels at a time: contiguous loads, transposed in registers.
      for (int64_t half = 0; half < 2; ++half) {
        const __m256 ray = half == 0 ? ray0 : ray1;
        const float* sh = s + half * 8 * k;
        for (int64_t j0 = 0; j0 < k; j0 += 8) {
          __m256 r[8];
          for (int64_t p = 0; p < 8; ++p) r[p] = _mm256_loadu_ps(sh + p * k + j0);
          Transpose8(r);  // r[q]: plane j0 + q of the eight pixels
          for (int64_t q = 0; q < 8; ++q) {
            const __m256 x = _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(a.gap[j0 + q]), ray), r[q]);
            _mm256_store_ps(minus_alpha + (j0 + q) * kBlock + half * 8,
                            Sleef_expm1f8_u10avx2(_mm256_sub_ps(zero, x)));
          }
        }
      }
    } else {
      for (int64_t j = 0; j < k; ++j) {
        const __m256 g = _mm256_set1_ps(a.gap[j]);
        const __m256 x0 =
            _mm256_mul_ps(_mm256_mul_ps(g, ray0), _mm256_i32gather_ps(s + j, offsets, 4));
        const __m256 x1 =
            _mm256_mul_ps(_mm256_mul_ps(g, ray1), _mm256_i32gather_ps(s + 8 * k + j, offsets, 4));
        _mm256_store_ps(minus_alpha + j * kBlock, Sleef_expm1f8_u10avx2(_mm256_sub_ps(zero, x0)));
        _mm256_store_ps(minus_alpha + j * kBlock + 8,
                        Sleef_expm1f8_u10avx2(_mm256_sub_ps(zero, x1)));
      }
    }
    __m256d t[4], ws[4], wz[4], wzz[4];
    for (int64_t q = 0; q < 4; ++q) {
      t[q] = _mm256_set1_pd(1.0);
      ws[q] = wz[q] = wzz[q] = _mm256_setzero_pd();
    }
    for (int64_t j = 0; j < k; ++j) {
      const __m256d z = _mm256_set1_pd(a.depth_m[j]);
      const __m256d zz = _mm256_set1_pd(a.depth_m[j] * a.depth_m[j]);
      for (int64_t q = 0; q < 4; ++q) {
        // w = T alpha = -(T (-alpha)); T -= w
        const __m256d ma = _mm256_cvtps_pd(_mm_load_ps(minus_alpha + j * kBlock + 4 * q));
        const __m256d w = _mm256_sub_pd(_mm256_setzero_pd(), _mm256_mul_pd(t[q], ma));
        ws[q] = _mm256_add_pd(ws[q], w);
        wz[q] = _mm256_fmadd_pd(w, z, wz[q]);
        wzz[q] = _mm256_fmadd_pd(w, zz, wzz[q]);
        t[q] = _mm256_sub_pd(t[q], w);
      }
    }
    for (int64_t q = 0; q < 4; ++q)
      Finish(ws[q], wz[q], wzz[q], a.normalise, a.depth_out + i + 4 * q,
             a.uncertainty_out + i + 4 * q);
  }
  if (i < a.count) {  // the last pixels, fewer than a block (or more planes than kMaxPlanes)
    RenderPixelsArgs rest = a;
    rest.sigma = a.sigma + i * k;
    rest.ray = a.ray + i;
    rest.count = a.count - i;
    rest.depth_out = a.depth_out + i;
    rest.uncertainty_out = a.uncertainty_out + i;
    RenderPixelsScalar(rest);
  }
}

}  // namespace devo::net::detail
