#include "core/net/inference_ops.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace devo::net {
namespace {

constexpr auto kNhwc = torch::MemoryFormat::ChannelsLast;

// p: [B, C, H + 2, W + 2] whose interior holds the image; writes the reflected border.
void FillReflectedBorder(const torch::Tensor& p) {
  const int64_t h = p.size(2) - 2, w = p.size(3) - 2;
  p.narrow(2, 0, 1).copy_(p.narrow(2, 2, 1));
  p.narrow(2, h + 1, 1).copy_(p.narrow(2, h - 1, 1));
  p.narrow(3, 0, 1).copy_(p.narrow(3, 2, 1));  // the rows first, so the corners follow
  p.narrow(3, w + 1, 1).copy_(p.narrow(3, w - 1, 1));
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
  p.narrow(2, 1, h).narrow(3, 1, w).copy_(x);
  FillReflectedBorder(p);
  return p;
}

torch::Tensor UpsampleConcatReflectPad(const torch::Tensor& x, const torch::Tensor& skip) {
  const int64_t b = x.size(0), cx = x.size(1), h = x.size(2), w = x.size(3);
  const bool has_skip = skip.defined();
  if (!FusedInferencePath(x) || (has_skip && !skip.is_contiguous(kNhwc))) {
    torch::Tensor up = torch::upsample_nearest2d(x, {2 * h, 2 * w});
    if (has_skip) up = torch::cat({up, skip}, 1);
    return torch::reflection_pad2d(up, {1, 1, 1, 1});
  }
  const int64_t cs = has_skip ? skip.size(1) : 0;
  TORCH_CHECK(!has_skip || (skip.size(0) == b && skip.size(2) == 2 * h && skip.size(3) == 2 * w),
              "skip features must be twice the size of the upsampled input");
  torch::Tensor p =
      torch::empty({b, cx + cs, 2 * h + 2, 2 * w + 2}, x.options().memory_format(kNhwc));
  const torch::Tensor inner = p.narrow(2, 1, 2 * h).narrow(3, 1, 2 * w);
  // The upsampled part as [B, C, H, 2, W, 2]: each input pixel written to its 2 x 2 block.
  const torch::Tensor up = inner.narrow(1, 0, cx);
  const auto st = up.strides();
  up.as_strided({b, cx, h, 2, w, 2}, {st[0], st[1], 2 * st[2], st[2], 2 * st[3], st[3]},
                up.storage_offset())
      .copy_(x.unsqueeze(3).unsqueeze(5).expand({b, cx, h, 2, w, 2}));
  if (has_skip) inner.narrow(1, cx, cs).copy_(skip);
  FillReflectedBorder(p);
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
  const double* zp = z.data_ptr<double>();
  float* dp = out.depth.data_ptr<float>();
  float* up = out.uncertainty.data_ptr<float>();
  const int64_t pixels = h * w;
  const bool normalise = options.normalize_weights;
  // alpha_k = 1 - exp(-sigma_k delta_k), delta_k = (z_{k+1} - z_k) |ray| (in float, as the
  // renderer), as -expm1: exact for the thin densities an empty volume has, where 1 - exp
  // loses every digit in float. Computed for all pixels at once by ATen's vectorised expm1
  // (a scalar expm1 per plane and pixel was measured at ~4 % of the R18 depth net's call).
  const torch::Tensor gap = torch::cat({z.narrow(1, 1, k - 1) - z.narrow(1, 0, k - 1),
                                        torch::full({b, 1}, options.last_interval_m, z.options())},
                                       1)
                                .to(torch::kFloat32);
  torch::Tensor alpha = torch::empty_like(sigma);  // channels-last, as sigma
  torch::mul_out(alpha, gap.view({b, k, 1, 1}), ray.view({1, 1, h, w}));
  alpha.mul_(sigma).neg_().expm1_().neg_();
  const float* ap_all = alpha.data_ptr<float>();
  at::parallel_for(0, b * pixels, 2048, [&](int64_t begin, int64_t end) {
    std::vector<double> wk(static_cast<size_t>(k));
    for (int64_t i = begin; i < end; ++i) {
      const double* zb = zp + (i / pixels) * k;
      const float* ap = ap_all + i * k;  // channels-last: a pixel's K planes are adjacent
      double t = 1.0, wsum = 0.0, wz = 0.0;
      for (int64_t j = 0; j < k; ++j) {
        const double a = ap[j];
        const double wj = t * a;
        wk[static_cast<size_t>(j)] = wj;
        wsum += wj;
        wz += wj * zb[j];
        t *= 1.0 - a;
      }
      const double norm = std::max(wsum, 1e-5);
      const double mean = wz / norm;
      double var = 0.0;
      for (int64_t j = 0; j < k; ++j) {
        const double d = zb[j] - mean;
        var += wk[static_cast<size_t>(j)] * d * d;
      }
      dp[i] = static_cast<float>(normalise ? wz / (wsum + 1e-5) : wz);
      up[i] = static_cast<float>(std::sqrt(std::max(var / norm, 1e-12)));
    }
  });
  return out;
}

}  // namespace devo::net
