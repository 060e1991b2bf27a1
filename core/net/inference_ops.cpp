#include "core/net/inference_ops.h"

#include "core/net/render_kernel.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cstring>

namespace devo::net {
namespace {

constexpr auto kNhwc = torch::MemoryFormat::ChannelsLast;

// Index of padded position i (0 .. n + 1) in an axis of n with a reflected border of one.
inline int64_t Reflected(int64_t i, int64_t n) {
  if (i == 0) return 1;
  if (i == n + 1) return n - 2;
  return i - 1;
}

inline void CopyFloats(float* __restrict dst, const float* __restrict src, int64_t n) {
  for (int64_t c = 0; c < n; ++c) dst[c] = src[c];
}

// Writes `dst`, channels-last [B, cx + cs, H + 2, W + 2]: the reflection-padded
// concatenation of x (channels-last [B, cx, H / up, W / up], nearest-upsampled by up = 1 or 2)
// and skip (channels-last [B, cs, H, W], or none when cs = 0). One pass, each output row once,
// rows spread over the threads.
void WritePadded(const float* x, int64_t cx, int64_t up, const float* skip, int64_t cs, int64_t b,
                 int64_t h, int64_t w, float* dst) {
  const int64_t c = cx + cs, hx = h / up, wx = w / up, wp = w + 2;
  const int64_t rows = b * (h + 2);
  const int64_t grain = std::max<int64_t>(1, 16384 / std::max<int64_t>(1, wp * c));
  at::parallel_for(0, rows, grain, [&](int64_t begin, int64_t end) {
    for (int64_t row = begin; row < end; ++row) {
      const int64_t image = row / (h + 2);
      const int64_t y = Reflected(row % (h + 2), h);
      const float* xr = x + ((image * hx + y / up) * wx) * cx;
      float* dr = dst + row * wp * c;
      if (up == 1 && cs == 0) {
        // The interior is the source row as it is; then the two border pixels.
        std::memcpy(dr + c, xr, static_cast<size_t>(w * c) * sizeof(float));
        CopyFloats(dr, xr + c, c);
        CopyFloats(dr + (w + 1) * c, xr + (w - 2) * c, c);
        continue;
      }
      const float* sr = cs > 0 ? skip + ((image * h + y) * w) * cs : nullptr;
      for (int64_t col = 0; col < wp; ++col) {
        const int64_t u = Reflected(col, w);
        float* d = dr + col * c;
        CopyFloats(d, xr + (u / up) * cx, cx);
        if (cs > 0) CopyFloats(d + cx, sr + u * cs, cs);
      }
    }
  });
}

}  // namespace

bool FusedInferencePath(const torch::Tensor& x) {
  return !torch::GradMode::is_enabled() && x.dim() == 4 && x.is_contiguous(kNhwc) &&
         x.size(2) >= 2 && x.size(3) >= 2 && x.scalar_type() == torch::kFloat32;
}

torch::Tensor ReflectPad1(const torch::Tensor& x) {
  if (!FusedInferencePath(x)) return torch::reflection_pad2d(x, {1, 1, 1, 1});
  const int64_t h = x.size(2), w = x.size(3);
  torch::Tensor p =
      torch::empty({x.size(0), x.size(1), h + 2, w + 2}, x.options().memory_format(kNhwc));
  WritePadded(x.data_ptr<float>(), x.size(1), 1, nullptr, 0, x.size(0), h, w, p.data_ptr<float>());
  return p;
}

torch::Tensor UpsampleConcatReflectPad(const torch::Tensor& x, const torch::Tensor& skip) {
  const int64_t b = x.size(0), cx = x.size(1), h = x.size(2), w = x.size(3);
  const bool has_skip = skip.defined();
  if (!FusedInferencePath(x) || (has_skip && !FusedInferencePath(skip))) {
    torch::Tensor up = torch::upsample_nearest2d(x, {2 * h, 2 * w});
    if (has_skip) up = torch::cat({up, skip}, 1);
    return torch::reflection_pad2d(up, {1, 1, 1, 1});
  }
  const int64_t cs = has_skip ? skip.size(1) : 0;
  TORCH_CHECK(!has_skip || (skip.size(0) == b && skip.size(2) == 2 * h && skip.size(3) == 2 * w),
              "skip features must be twice the size of the upsampled input");
  torch::Tensor p =
      torch::empty({b, cx + cs, 2 * h + 2, 2 * w + 2}, x.options().memory_format(kNhwc));
  WritePadded(x.data_ptr<float>(), cx, 2, has_skip ? skip.data_ptr<float>() : nullptr, cs, b, 2 * h,
              2 * w, p.data_ptr<float>());
  return p;
}

RenderOutput RenderDepthInference(const torch::Tensor& sigma_in, const torch::Tensor& plane_depth,
                                  const torch::Tensor& ray_factor, const RenderOptions& options) {
  TORCH_CHECK(sigma_in.dim() == 4 && sigma_in.scalar_type() == torch::kFloat32,
              "sigma must be a float [B, K, H, W]");
  const int64_t b = sigma_in.size(0), k = sigma_in.size(1), h = sigma_in.size(2),
                w = sigma_in.size(3);
  TORCH_CHECK(plane_depth.dim() == 2 && plane_depth.size(0) == b && plane_depth.size(1) == k,
              "plane_depth must be [B, K]");
  TORCH_CHECK(ray_factor.numel() == h * w, "ray_factor must be [1, 1, H, W]");
  const torch::Tensor sigma = sigma_in.is_contiguous(kNhwc) ? sigma_in : sigma_in.contiguous(kNhwc);
  const torch::Tensor z = plane_depth.to(torch::kFloat64).contiguous();
  const torch::Tensor ray = ray_factor.to(torch::kFloat32).contiguous();
  RenderOutput out;
  out.depth =
      torch::empty({b, 1, h, w}, sigma.options().memory_format(torch::MemoryFormat::Contiguous));
  out.uncertainty = torch::empty_like(out.depth);
  const int64_t pixels = h * w;
  // The interval to the next plane, in float as the renderer computes it (the last: the far
  // interval).
  const torch::Tensor gap = torch::cat({z.narrow(1, 1, k - 1) - z.narrow(1, 0, k - 1),
                                        torch::full({b, 1}, options.last_interval_m, z.options())},
                                       1)
                                .to(torch::kFloat32)
                                .contiguous();
  const auto kernel =
      detail::Avx2Available() ? detail::RenderPixelsAvx2 : detail::RenderPixelsScalar;
  detail::RenderPixelsArgs args;
  args.planes = k;
  args.normalise = options.normalize_weights;
  const float* sp = sigma.data_ptr<float>();
  const float* gp = gap.data_ptr<float>();
  const double* zp = z.data_ptr<double>();
  const float* rp = ray.data_ptr<float>();
  float* dp = out.depth.data_ptr<float>();
  float* up = out.uncertainty.data_ptr<float>();
  // Pixel ranges of 2048, cut where one image of the batch ends.
  at::parallel_for(0, b * pixels, 2048, [&](int64_t begin, int64_t end) {
    while (begin < end) {
      const int64_t image = begin / pixels;
      const int64_t stop = std::min(end, (image + 1) * pixels);
      detail::RenderPixelsArgs part = args;
      part.sigma = sp + begin * k;  // channels-last: a pixel's K planes are adjacent
      part.gap = gp + image * k;
      part.depth_m = zp + image * k;
      part.ray = rp + (begin - image * pixels);
      part.count = stop - begin;
      part.depth_out = dp + begin;
      part.uncertainty_out = up + begin;
      kernel(part);
      begin = stop;
    }
  });
  return out;
}

}  // namespace devo::net
