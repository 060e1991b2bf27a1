// Inference-only forms of DevNet's memory-bound steps, for channels-last (NHWC) tensors
// without autograd. Each gives what the plain LibTorch ops give (the tests compare them), but
// in fewer passes over memory: the decoder's nearest upsampling, skip concatenation and
// reflection padding write one tensor once (LibTorch writes three and converts the padded one
// back from NCHW, since reflection_pad2d does not keep the channels-last layout), and the
// volume rendering of depth and uncertainty is one pass over the densities instead of about
// fifteen. Anything else (autograd on, other layouts) falls back to the plain ops.
#pragma once

#include <torch/torch.h>

#include "core/net/volume_renderer.h"

namespace devo::net {

/// True when `x` can take the fused paths: no autograd recording and channels-last.
bool FusedInferencePath(const torch::Tensor& x);

/// reflection_pad2d(x, {1, 1, 1, 1}), in x's layout.
torch::Tensor ReflectPad1(const torch::Tensor& x);

/// reflection_pad2d(cat({upsample_nearest2d(x, 2x), skip}, 1), {1, 1, 1, 1}); `skip` may be
/// undefined (no concatenation). `skip` must be [B, C_s, 2H, 2W].
torch::Tensor UpsampleConcatReflectPad(const torch::Tensor& x, const torch::Tensor& skip);

/// max_pool2d(x, 3, 2, 1), the ResNet stem's pooling, by oneDNN's inference pooling (no
/// indices; max_pool.cpp). Other inputs: LibTorch's max_pool2d.
torch::Tensor MaxPool3x3Stride2(const torch::Tensor& x);

/// Depth and uncertainty as RenderDepth gives them (its `weights` left undefined), in one pass
/// over `sigma` [B, K, H, W] (any layout; fastest channels-last). alpha by expm1, the
/// transmittance as the running product of 1 - alpha, sums in double: closer to a double
/// precision rendering than RenderDepth in float (tested).
RenderOutput RenderDepthInference(const torch::Tensor& sigma, const torch::Tensor& plane_depth,
                                  const torch::Tensor& ray_factor, const RenderOptions& options);

}  // namespace devo::net
