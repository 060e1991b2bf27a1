// DevNet's self-supervised loss terms (paper eqn 10, Monodepth2's conventions), each usable
// on its own so that every term can be switched off for an ablation. Tensors are [B, C, H, W]
// images in [0, 1] unless stated.
#pragma once

#include <torch/torch.h>

namespace devo::train {

/// Monodepth2's SSIM dissimilarity per pixel and channel: clamp((1 - SSIM) / 2, 0, 1) with
/// 3x3 mean pooling over a reflection-padded image, C1 = 0.01^2, C2 = 0.03^2.
torch::Tensor SsimDissimilarity(const torch::Tensor& x, const torch::Tensor& y);

/// pe(x, y) = 0.85 SSIM dissimilarity + 0.15 |x - y|, averaged over channels: [B, 1, H, W].
torch::Tensor PhotometricError(const torch::Tensor& x, const torch::Tensor& y,
                               double ssim_weight = 0.85);

/// Pixel coordinates of target pixels seen in a source camera.
struct Projection {
  torch::Tensor grid;   ///< [B, H, W, 2] for grid_sample (align_corners = true convention)
  torch::Tensor depth;  ///< [B, 1, H, W] depth of the target points in the source frame
  torch::Tensor valid;  ///< [B, 1, H, W] float, 1 where the point is in front and inside
};

/// Back-projects `depth` [B, 1, H, W] with `k` [B, 3, 3] (pixel centres at integers), moves
/// the points by `source_from_target` [B, 4, 4] and projects them with `k`.
Projection ProjectIntoSource(const torch::Tensor& depth, const torch::Tensor& k,
                             const torch::Tensor& source_from_target);

/// Bilinear sampling of `source` at `grid` (border padding).
torch::Tensor Sample(const torch::Tensor& source, const torch::Tensor& grid);

/// Monodepth2's minimum reprojection with the identity automask M_i: the per-pixel minimum
/// over the reprojection errors of all sources and (when `automask`) their identity errors
/// plus a tiny seeded jitter. Returns the mean loss; `mask_out` (if given) receives M_i, 1
/// where a reprojection won.
torch::Tensor MinReprojectionLoss(const std::vector<torch::Tensor>& reprojection,
                                  const std::vector<torch::Tensor>& identity, bool automask,
                                  torch::Tensor* mask_out = nullptr);

/// Edge-aware smoothness of the mean-normalised disparity (Monodepth2's get_smooth_loss).
torch::Tensor SmoothnessLoss(const torch::Tensor& disparity, const torch::Tensor& image);

/// The brightness regulariser L_r = mean((a - 1)^2 + b^2) over the batch.
torch::Tensor BrightnessRegulariser(const torch::Tensor& a, const torch::Tensor& b);

/// The occlusion mask M_o: 1 where |z_t - z_s| / (z_t + z_s) < gamma, z_t the depth of the
/// target points in the source frame, z_s the source depth sampled where they project.
torch::Tensor OcclusionMask(const torch::Tensor& z_target_in_source,
                            const torch::Tensor& z_source_sampled, double gamma);

}  // namespace devo::train
