// DevNet's pose module: a ResNet encoder on the concatenated pair (6 channels, temporal
// order) and Monodepth2's pose decoder (squeeze 1x1, two 3x3, 1x1 head, spatial mean, x0.01)
// widened to 8 outputs: axis-angle (3), translation (3) and the brightness parameters
// a = exp(raw_a), b = raw_b that map the warped source onto the target (a I + b).
// Parameter names: "net.0" (squeeze), "net.1", "net.2" (pose_0, pose_1), "net.3" (pose_2).
#pragma once

#include <torch/torch.h>

#include <array>

#include "core/net/packed_conv.h"

namespace devo::net {

struct PoseOutput {
  torch::Tensor axis_angle;   ///< [B, 3]
  torch::Tensor translation;  ///< [B, 3]
  torch::Tensor a;            ///< [B] gain, > 0
  torch::Tensor b;            ///< [B] bias
};

class PoseDecoderImpl : public torch::nn::Module {
 public:
  explicit PoseDecoderImpl(int64_t encoder_channels);
  PoseOutput forward(const torch::Tensor& last_feature);
  /// Sets the head's translation bias so that a pair starts at `second_from_first_t` (metres)
  /// before any input contributes (an untrained network's mean output is near zero).
  void SetInitialTranslation(double tx, double ty, double tz);

 private:
  torch::nn::ModuleList net_;
  std::array<PackedConv, 3> packed_;  // the ReLU convolutions at inference (channels-last)
};
TORCH_MODULE(PoseDecoder);

/// Rodrigues: [B, 3] axis-angle to [B, 3, 3] rotation (theta + 1e-7 in the normalisation, as
/// Monodepth2), differentiable.
torch::Tensor AxisAngleToMatrix(const torch::Tensor& axis_angle);

/// The 4x4 transform T(t) R, or its inverse R^T T(-t) when `invert` (Monodepth2's
/// transformation_from_parameters): [B, 4, 4].
torch::Tensor TransformFromParameters(const torch::Tensor& axis_angle,
                                      const torch::Tensor& translation, bool invert);

}  // namespace devo::net
