// DevNet's training objective (paper eqn 10) on one batch:
//   L = (1/S) sum_s [ L_p,s + alpha L_s,s / 2^s + beta L_d,s ] + eta L_r
// with L_p the minimum over sources of pe(I_t, a I_st + b) under the identity automask M_i
// and the occlusion mask M_o, L_s edge-aware smoothness, L_d the depth-consistency loss
// rendered from the source density volume, and L_r the brightness regulariser. Each term can
// be switched off for an ablation (TrainLossOptions).
//
// Geometry: frames are (target, prev, next); the pose network sees (prev, target) and
// (target, next) and gives second_from_first; its (a, b) map the second image onto the first
// (a I_second + b ~ I_first), so the warped prev source is (I - b) / a and the warped next
// source a I + b. Warping happens at full resolution for every scale (Monodepth2).
// Source depths and volumes (for M_o and L_d) are computed without gradient, as the released
// code does: L_d pulls the target depth towards what the source volume renders.
#pragma once

#include <torch/torch.h>

#include <array>
#include <functional>

#include "core/config/train_config.h"
#include "core/net/devnet.h"
#include "core/train/batch_loader.h"

namespace devo::train {

struct LossTerms {
  torch::Tensor total;  ///< scalar, differentiable
  double photometric = 0, smoothness = 0, depth_consistency = 0, brightness = 0;
  double distillation = 0;    ///< DistillationLoss (unweighted), 0 when off
  double automask_kept = 0;   ///< fraction of pixels where a reprojection beat the identity
  double occlusion_kept = 0;  ///< fraction of (pixel, source) pairs M_o keeps, scale 0
};

/// The relative pose of each source: [B, 4, 4] source_from_target for prev and next, and the
/// brightness parameters [B] of each pair.
struct PairMotion {
  torch::Tensor prev_from_target, next_from_target;
  torch::Tensor a_prev, b_prev, a_next, b_next;
};

/// Runs the pose network on both pairs of `colour_aug` frames.
PairMotion PredictPairMotion(net::DevNet& model, const torch::Tensor& colour_aug);

/// L_d's core: renders the target depth from `source_sigma` [B, K, h, w] (planes
/// `plane_depth` [B, K], shared by target and source) sampled at the target rays' plane
/// points moved by `source_from_target` [B, 4, 4]; `k` [B, 3, 3] are the intrinsics at h x w.
/// `valid_out` receives where at least half the ray's weight came from inside the source
/// volume.
torch::Tensor RenderFromSourceVolume(const torch::Tensor& source_sigma,
                                     const torch::Tensor& plane_depth, const torch::Tensor& k,
                                     const torch::Tensor& source_from_target,
                                     const net::RenderOptions& render,
                                     torch::Tensor* valid_out = nullptr);

/// Intrinsics [B, 3, 3] of the scale-s grid (pixel centres u_s = (u + 0.5) / 2^s - 0.5).
torch::Tensor ScaleIntrinsics(const torch::Tensor& k, int scale);

/// What the loss needs from the networks for one batch.
struct Predictions {
  /// The target frame's density volumes and rendered depths, scales 0..3 (with gradient).
  net::DepthOutputs target;
  /// Prev and next frames' volumes and depths (without gradient), for M_o (scale 0 depth)
  /// and L_d (all scales' volumes); empty when neither term is on.
  std::array<net::DepthOutputs, 2> sources;
  PairMotion motion;
};

/// The planes a training step renders with: the paper's decoder is conditioned on each
/// plane's embedding, so every image gets one uniform sample per inverse-depth bin (drawn from
/// `generator`); the released decoder has no plane input (its K outputs belong to fixed bins),
/// so it gets the bin centres, the planes it is evaluated with.
net::Planes TrainingPlanes(const net::DevNetConfig& config, int64_t batch,
                           at::Generator& generator);

/// Runs the networks on `batch` as the loss `options` needs them.
Predictions Predict(net::DevNet& model, const Batch& batch, const net::Planes& planes,
                    const TrainLossOptions& options);

/// One shard of a global batch in data-parallel training. Every term of the objective is a
/// mean over equally weighted samples except L_d, whose normaliser (the number of valid
/// pixels, plus one) belongs to the whole global batch: with a shard, L_d's denominator is the
/// sum over ranks of the valid pixels, scaled so that `fraction` times each rank's terms,
/// summed over the ranks, is exactly the objective of the global batch.
struct BatchShard {
  double fraction = 1.0;  ///< this shard's share of the global batch
  /// The sum of a (no-gradient) tensor over the ranks.
  std::function<torch::Tensor(const torch::Tensor&)> sum_over_ranks;
};

/// The objective from given predictions, whichever model (or ground truth) made them.
/// `render` are the options L_d renders the source volumes with.
LossTerms ComputeLoss(const Batch& batch, const Predictions& predictions, const net::Planes& planes,
                      const TrainLossOptions& options, const net::RenderOptions& render,
                      const BatchShard* shard = nullptr);

/// Learning without forgetting's term for depth: the sum over the samples given of
/// mean |log depth - log teacher| over their pixels, divided by `batch_size`, the samples of
/// the whole batch (those without a teacher count 0, so that data-parallel shards weighted by
/// their fraction sum to the global batch's value). `depth`, `teacher` [N, 1, H, W], positive;
/// the teacher gets no gradient.
torch::Tensor DistillationLoss(const torch::Tensor& depth, const torch::Tensor& teacher,
                               int64_t batch_size);

/// Whether every gradient `model` holds is finite (a step with one that is not is skipped).
bool GradientsFinite(net::DevNet& model);

/// Predict, then the objective. `planes` are the (training: stratified random) planes.
LossTerms ComputeLoss(net::DevNet& model, const Batch& batch, const net::Planes& planes,
                      const TrainLossOptions& options, const BatchShard* shard = nullptr);

}  // namespace devo::train
