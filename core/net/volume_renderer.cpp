#include "core/net/volume_renderer.h"

namespace devo::net {

torch::Tensor RayLengthFactors(double fx, double fy, double cx, double cy, int64_t height,
                               int64_t width) {
  const auto opts = torch::TensorOptions().dtype(torch::kFloat64);
  const torch::Tensor u = torch::arange(width, opts).view({1, width});
  const torch::Tensor v = torch::arange(height, opts).view({height, 1});
  const torch::Tensor x = (u - cx) / fx, y = (v - cy) / fy;
  return torch::sqrt(x * x + y * y + 1.0).to(torch::kFloat32).view({1, 1, height, width});
}

RenderOutput RenderDepth(const torch::Tensor& sigma, const torch::Tensor& plane_depth,
                         const torch::Tensor& ray_factor, const RenderOptions& options) {
  TORCH_CHECK(sigma.dim() == 4, "sigma must be [B, K, H, W]");
  TORCH_CHECK(plane_depth.dim() == 2 && plane_depth.size(0) == sigma.size(0) &&
                  plane_depth.size(1) == sigma.size(1),
              "plane_depth must be [B, K]");
  const int64_t k = sigma.size(1);
  const torch::Tensor z = plane_depth.view({sigma.size(0), k, 1, 1});
  // Intervals along the ray: [B, K, H, W].
  torch::Tensor gaps =
      torch::cat({z.narrow(1, 1, k - 1) - z.narrow(1, 0, k - 1),
                  torch::full({sigma.size(0), 1, 1, 1}, options.last_interval_m, z.options())},
                 1);
  const torch::Tensor delta = gaps * ray_factor;
  const torch::Tensor optical = sigma * delta;  // sigma_k delta_k
  const torch::Tensor alpha = 1.0 - torch::exp(-optical);
  // T_k = exp(-sum_{j<k} sigma_j delta_j): an exclusive cumulative sum, stable in log space.
  const torch::Tensor transmittance = torch::exp(-(torch::cumsum(optical, 1) - optical));
  RenderOutput out;
  out.weights = transmittance * alpha;
  const torch::Tensor weight_sum = out.weights.sum(1, true);
  torch::Tensor depth = (out.weights * z).sum(1, true);
  const torch::Tensor norm = weight_sum.clamp_min(1e-5);
  if (options.normalize_weights) depth = depth / (weight_sum + 1e-5);
  out.depth = depth;
  const torch::Tensor mean = (out.weights * z).sum(1, true) / norm;
  out.uncertainty =
      torch::sqrt(((out.weights * (z - mean).pow(2)).sum(1, true) / norm).clamp_min(1e-12));
  return out;
}

Planes MakePlanes(int64_t batch, const PlaneOptions& o, bool random,
                  c10::optional<at::Generator> generator) {
  TORCH_CHECK(o.planes >= 2 && o.min_depth_m > 0 && o.max_depth_m > o.min_depth_m,
              "bad plane options");
  const double near_disp = 1.0 / o.min_depth_m, far_disp = 1.0 / o.max_depth_m;
  const double width = (near_disp - far_disp) / static_cast<double>(o.planes);
  const auto opts = torch::TensorOptions().dtype(torch::kFloat32);
  // Bin k spans disparities [near - (k+1) width, near - k width]: k = 0 is the nearest.
  torch::Tensor offset = random ? torch::rand({batch, o.planes}, std::move(generator), opts)
                                : torch::full({batch, o.planes}, 0.5, opts);
  const torch::Tensor k = torch::arange(o.planes, opts).view({1, o.planes});
  const torch::Tensor disparity = near_disp - (k + offset) * width;
  Planes p;
  p.depth = 1.0 / disparity;
  p.disparity = (disparity - far_disp) / (near_disp - far_disp);
  return p;
}

}  // namespace devo::net
