// Small building blocks shared by the DevNet decoders.
#pragma once

#include <torch/torch.h>

#include "core/net/inference_ops.h"
#include "core/net/packed_conv.h"

namespace devo::net {

/// y, or the activation of y (ELU and ReLU in place when no autograd records them).
inline torch::Tensor Activate(torch::Tensor y, ConvActivation activation) {
  const bool in_place = !torch::GradMode::is_enabled();
  switch (activation) {
    case ConvActivation::kNone:
      return y;
    case ConvActivation::kRelu:
      return in_place ? torch::relu_(y) : torch::relu(y);
    case ConvActivation::kElu:
      return in_place ? torch::elu_(y) : torch::elu(y);
    case ConvActivation::kReluPlusEpsilon:
      return in_place ? torch::relu_(y).add_(1e-8) : torch::relu(y) + 1e-8;
  }
  return y;
}

// Monodepth2's Conv3x3 (also the released decoder's conv3): reflection pad 1, then a 3x3
// convolution with bias, registered as "conv". At inference (channels-last, no autograd) the
// convolution and the activation asked for run as one PackedConv.
class Conv3x3Impl : public torch::nn::Module {
 public:
  Conv3x3Impl(int64_t in, int64_t out)
      : conv_(register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 3)))) {}
  torch::Tensor forward(const torch::Tensor& x) { return conv_(ReflectPad1(x)); }
  /// activation(conv(pad(x))).
  torch::Tensor Forward(const torch::Tensor& x, ConvActivation activation) {
    return ForwardPadded(ReflectPad1(x), activation);
  }
  /// The convolution of an input padded already, then `activation`.
  torch::Tensor ForwardPadded(const torch::Tensor& padded,
                              ConvActivation activation = ConvActivation::kNone) {
    if (PackedConv::Usable(padded))
      return packed_.Run(padded, conv_->weight, conv_->bias, 1, 0, activation);
    return Activate(conv_(padded), activation);
  }
  // The same convolution of [x, c] where c is `constant` ([B, C_c]) tiled over the image:
  // with reflection padding a constant channel stays constant, so its contribution is the
  // per-output bias (sum over the 3x3 taps of its weights) . c. Exact, and it saves the
  // convolution over the tiled channels.
  torch::Tensor ForwardWithConstant(const torch::Tensor& x, const torch::Tensor& constant,
                                    ConvActivation activation = ConvActivation::kNone) {
    return ForwardPaddedWithConstant(ReflectPad1(x), constant, activation);
  }
  torch::Tensor ForwardPaddedWithConstant(const torch::Tensor& padded,
                                          const torch::Tensor& constant,
                                          ConvActivation activation = ConvActivation::kNone) {
    const int64_t c = padded.size(1);
    const torch::Tensor& w = conv_->weight;
    const torch::Tensor tap_sum = w.narrow(1, c, w.size(1) - c).sum({2, 3});  // [out, C_c]
    const torch::Tensor extra = torch::matmul(constant, tap_sum.t());         // [B, out]
    if (padded.size(0) == 1) {
      // One image: the constant's share is a bias of its own, added inside the convolution.
      const torch::Tensor bias = conv_->bias + extra.squeeze(0);
      if (PackedConv::Usable(padded))
        return packed_.Run(padded, MainWeight(c), bias, 1, 0, activation);
      return Activate(torch::conv2d(padded, MainWeight(c), bias), activation);
    }
    return Activate(
        torch::conv2d(padded, MainWeight(c), conv_->bias) + extra.unsqueeze(2).unsqueeze(3),
        activation);
  }

 private:
  // The weights of the first c input channels. Without autograd they are kept in the layout
  // of the full weight (channels-last at inference), made again whenever the weight changes
  // (its storage or its version counter): a narrowed view would be gathered into a fresh
  // tensor on every call. An inference tensor has no version counter and is keyed by its
  // storage alone (devo changes weights in place only under NoGradGuard, never in
  // InferenceMode, where they are inference tensors).
  torch::Tensor MainWeight(int64_t c) {
    const torch::Tensor& w = conv_->weight;
    if (torch::GradMode::is_enabled()) return w.narrow(1, 0, c);
    const auto format = w.is_contiguous(torch::MemoryFormat::ChannelsLast)
                            ? torch::MemoryFormat::ChannelsLast
                            : torch::MemoryFormat::Contiguous;
    const int64_t version = w.is_inference() ? -1 : static_cast<int64_t>(w._version());
    if (!main_weight_.defined() || main_weight_c_ != c || main_weight_ptr_ != w.data_ptr() ||
        main_weight_version_ != version) {
      main_weight_ = w.narrow(1, 0, c).contiguous(format);
      main_weight_c_ = c;
      main_weight_ptr_ = w.data_ptr();
      main_weight_version_ = version;
    }
    return main_weight_;
  }

  torch::nn::Conv2d conv_;
  PackedConv packed_;
  torch::Tensor main_weight_;
  int64_t main_weight_c_ = -1;
  const void* main_weight_ptr_ = nullptr;
  int64_t main_weight_version_ = -2;
};
TORCH_MODULE(Conv3x3);

}  // namespace devo::net
