// DevNet's depth by volume rendering over K fronto-parallel planes (paper eqns 1-2).
//
// Planes at depths z_0 < z_1 < ... < z_{K-1} (near to far) cut every pixel ray; the interval
// between plane k and k+1 along the ray has length delta_k = (z_{k+1} - z_k) |K^-1 (u, v, 1)|,
// the last one `last_interval_m`. With densities sigma_k >= 0:
//   alpha_k = 1 - exp(-sigma_k delta_k),  T_k = prod_{j<k} (1 - alpha_j),  w_k = T_k alpha_k,
//   Z = sum_k w_k z_k   (or normalised by sum_k w_k, the released code's choice).
// The per-pixel uncertainty is the standard deviation of depth under the weights.
#pragma once

#include <torch/torch.h>

namespace devo::net {

struct RenderOptions {
  double last_interval_m = 1e3;  ///< delta of the farthest plane (the released code's 1e3)
  bool normalize_weights =
      true;  ///< divide by sum w (released code; robust from scratch) or eqn 2 as is
};

struct RenderOutput {
  torch::Tensor depth;        ///< [B, 1, H, W] metres
  torch::Tensor weights;      ///< [B, K, H, W], sum over K <= 1
  torch::Tensor uncertainty;  ///< [B, 1, H, W] metres, sqrt(sum w (z - Z)^2 / sum w)
};

/// |K^-1 (u, v, 1)| for every pixel of an H x W image: [1, 1, H, W] (float). Pixel centres at
/// integer coordinates.
torch::Tensor RayLengthFactors(double fx, double fy, double cx, double cy, int64_t height,
                               int64_t width);

/// `sigma` [B, K, H, W] >= 0, `plane_depth` [B, K] increasing, `ray_factor` [1, 1, H, W] (or
/// [B, 1, H, W]: each sample its own intrinsics).
/// Differentiable in sigma (and plane_depth).
RenderOutput RenderDepth(const torch::Tensor& sigma, const torch::Tensor& plane_depth,
                         const torch::Tensor& ray_factor, const RenderOptions& options = {});

struct PlaneOptions {
  int64_t planes = 24;
  double min_depth_m = 0.1;
  double max_depth_m = 100.0;
};

struct Planes {
  torch::Tensor depth;      ///< [B, K] increasing (near to far)
  torch::Tensor disparity;  ///< [B, K] normalised to [0, 1] between 1/max and 1/min depth
};

/// Planes uniform in inverse depth between 1/max and 1/min: the K bin centres (inference), or
/// one uniform sample per bin and per image (training, `random` with `generator`).
Planes MakePlanes(int64_t batch, const PlaneOptions& options, bool random,
                  c10::optional<at::Generator> generator = c10::nullopt);

}  // namespace devo::net
