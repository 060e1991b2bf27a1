// The whole DevNet model (depth and pose) with its configuration.
#pragma once

#include <torch/torch.h>

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "core/net/depth_decoder.h"
#include "core/net/pose_net.h"
#include "core/net/released_decoder.h"
#include "core/net/resnet_encoder.h"
#include "core/net/volume_renderer.h"

namespace devo::net {

struct DevNetConfig {
  int depth_layers = 18;                          ///< ResNet-18 or -50 depth encoder
  int pose_layers = 18;                           ///< ResNet-18 or -50 pose encoder
  int64_t planes = 24;                            ///< K (8, 16, 24, 32 in the paper's ablation)
  int64_t height = 192, width = 640;              ///< network input resolution (multiples of 32)
  double min_depth_m = 0.1, max_depth_m = 100.0;  ///< plane range (inverse-depth bins)
  int64_t embedding_frequencies = 3;
  /// "paper" (Monodepth2 decoder with K-density heads and plane embedding, the default) or
  /// "released" (the authors' heavier attention decoder, no embedding).
  std::string decoder = "paper";
  bool softplus_density = false;
  RenderOptions render;
  /// Normalised intrinsics of the training data (Monodepth2's KITTI K): row 0 times the width,
  /// row 1 times the height give pixels.
  double fx_norm = 0.58, fy_norm = 1.92, cx_norm = 0.5, cy_norm = 0.5;

  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
  PlaneOptions plane_options() const { return {planes, min_depth_m, max_depth_m}; }
};

struct DepthOutputs {
  std::vector<torch::Tensor> sigma;  ///< the scales rendered, [B, K, H / 2^s, W / 2^s]
  /// Scales 0..3, or 0 only. Without autograd on channels-last tensors `weights` is not made
  /// (the one-pass renderer gives depth and uncertainty alone).
  std::vector<RenderOutput> render;
  Planes planes;
};

class DevNetImpl : public torch::nn::Module {
 public:
  explicit DevNetImpl(const DevNetConfig& config);

  /// Depth of `images` [B, 3, H, W] in [0, 1] at the network resolution; `fx..cy` in pixels of
  /// that resolution. Renders scales 0..3 when `all_scales`, else only scale 0 (and then only
  /// the scale-0 density head runs).
  DepthOutputs PredictDepth(const torch::Tensor& images, const Planes& planes, double fx, double fy,
                            double cx, double cy, bool all_scales);
  /// The same with each sample's own intrinsics `k` [B, 3, 3] (pixels of the network
  /// resolution): a training batch whose flipped samples have their principal point mirrored.
  DepthOutputs PredictDepth(const torch::Tensor& images, const Planes& planes,
                            const torch::Tensor& k, bool all_scales);
  /// Inference only (eval mode): folds the encoders' BatchNorms into their convolutions
  /// (ResnetEncoder::FoldBatchNorm); such a model is refused by SaveModel.
  void FoldBatchNorm();
  bool folded() const { return depth_encoder->folded() || pose_encoder->folded(); }
  /// Pose and brightness of the pair [B, 6, H, W] (first image, then second).
  PoseOutput PredictPose(const torch::Tensor& pair);

  const DevNetConfig& config() const { return config_; }
  ResnetEncoder depth_encoder{nullptr};
  DensityDecoder depth_decoder{nullptr};      ///< set for decoder "paper"
  ReleasedDecoder released_decoder{nullptr};  ///< set for decoder "released"
  /// Whichever decoder the config chose (registered as "depth_decoder").
  torch::nn::Module& decoder_module();
  ResnetEncoder pose_encoder{nullptr};
  PoseDecoder pose_decoder{nullptr};

 private:
  torch::Tensor RayFactors(int scale, double fx, double fy, double cx, double cy);
  /// Renders the decoder's densities of `images` with the ray factors `rays(scale)`.
  DepthOutputs Render(const torch::Tensor& images, const Planes& planes, bool all_scales,
                      const std::function<torch::Tensor(int)>& rays);
  DevNetConfig config_;
  // Ray length factors per scale, recomputed only when the intrinsics change.
  std::vector<torch::Tensor> ray_cache_;
  std::vector<std::array<double, 4>> ray_cache_key_;
};
TORCH_MODULE(DevNet);

/// Converts every 4-d parameter and buffer of `module` to channels-last memory layout
/// (NHWC), which oneDNN runs faster for some networks; values are unchanged.
void ToChannelsLast(torch::nn::Module& module);

/// Parameter count of a module.
int64_t CountParameters(const torch::nn::Module& module);

}  // namespace devo::net
