// ResNet-18/50 encoders with torchvision's layer layout and parameter names, as Monodepth2
// wraps them: every parameter lives under "encoder." (encoder.conv1.weight,
// encoder.layer1.0.bn1.running_mean, ...), so PyTorch state dicts map onto them key for key.
// Input: images in [0, 1], normalised inside as Monodepth2 does, (x - 0.45) / 0.225.
// FoldBatchNorm() (inference only, eval mode) folds every BatchNorm into the convolution before
// it (w' = w g / sqrt(v + eps), b' = beta - mean g / sqrt(v + eps)): the same function without
// the normalisation passes; the folded weights are not the checkpoint's any more. Folded and
// fed channels-last tensors without autograd, the convolutions run as PackedConv (oneDNN,
// weights packed once, ReLU and the residual addition fused).
// Torch-facing: only core/net and core/train include this header.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "core/net/batch_norm.h"
#include "core/net/packed_conv.h"

namespace devo::net {

class BasicBlockImpl : public torch::nn::Module {
 public:
  static constexpr int kExpansion = 1;
  BasicBlockImpl(int64_t in, int64_t planes, int64_t stride);
  torch::Tensor forward(const torch::Tensor& x);
  void FoldBatchNorm();

 private:
  bool folded_ = false;
  torch::nn::Conv2d conv1_{nullptr}, conv2_{nullptr};
  BatchNorm2d bn1_{nullptr}, bn2_{nullptr};
  torch::nn::Sequential downsample_{nullptr};
  PackedConv packed1_, packed2_, packed_down_;  // folded, channels-last inference
};
TORCH_MODULE(BasicBlock);

class BottleneckImpl : public torch::nn::Module {
 public:
  static constexpr int kExpansion = 4;
  BottleneckImpl(int64_t in, int64_t planes, int64_t stride);
  torch::Tensor forward(const torch::Tensor& x);
  void FoldBatchNorm();

 private:
  bool folded_ = false;
  torch::nn::Conv2d conv1_{nullptr}, conv2_{nullptr}, conv3_{nullptr};
  BatchNorm2d bn1_{nullptr}, bn2_{nullptr}, bn3_{nullptr};
  torch::nn::Sequential downsample_{nullptr};
  PackedConv packed1_, packed2_, packed3_, packed_down_;  // folded, channels-last inference
};
TORCH_MODULE(Bottleneck);

/// The torchvision ResNet trunk (no avgpool/fc), registered under "encoder".
class ResNetTrunkImpl : public torch::nn::Module {
 public:
  ResNetTrunkImpl(int layers, int input_channels);
  /// Features at 1/2 (relu(bn1(conv1))), 1/4, 1/8, 1/16, 1/32 of the input size.
  std::vector<torch::Tensor> forward(const torch::Tensor& x);
  void FoldBatchNorm();
  bool folded() const { return folded_; }

  torch::nn::Conv2d conv1{nullptr};
  BatchNorm2d bn1{nullptr};
  torch::nn::Sequential layer1{nullptr}, layer2{nullptr}, layer3{nullptr}, layer4{nullptr};

 private:
  bool folded_ = false;
  PackedConv packed_conv1_;
};
TORCH_MODULE(ResNetTrunk);

class ResnetEncoderImpl : public torch::nn::Module {
 public:
  /// `layers` 18 or 50; `input_images` 1 (depth, 3 channels) or 2 (pose, 6 channels).
  ResnetEncoderImpl(int layers, int input_images);
  /// `images` [B, 3 * input_images, H, W] in [0, 1]; returns the five feature maps.
  std::vector<torch::Tensor> forward(const torch::Tensor& images);
  const std::vector<int64_t>& num_ch_enc() const { return num_ch_enc_; }
  /// See the file comment: for inference only, in eval mode.
  void FoldBatchNorm() { encoder_->FoldBatchNorm(); }
  bool folded() const { return encoder_->folded(); }

 private:
  ResNetTrunk encoder_{nullptr};
  std::vector<int64_t> num_ch_enc_;
};
TORCH_MODULE(ResnetEncoder);

}  // namespace devo::net
