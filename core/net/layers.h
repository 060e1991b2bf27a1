// Small building blocks shared by the DevNet decoders.
#pragma once

#include <torch/torch.h>

#include "core/net/inference_ops.h"

namespace devo::net {

// Monodepth2's Conv3x3 (also the released decoder's conv3): reflection pad 1, then a 3x3
// convolution with bias, registered as "conv".
class Conv3x3Impl : public torch::nn::Module {
 public:
  Conv3x3Impl(int64_t in, int64_t out)
      : conv_(register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 3)))) {}
  torch::Tensor forward(const torch::Tensor& x) { return conv_(ReflectPad1(x)); }
  /// The convolution of an input padded already.
  torch::Tensor ForwardPadded(const torch::Tensor& padded) { return conv_(padded); }
  // The same convolution of [x, c] where c is `constant` ([B, C_c]) tiled over the image:
  // with reflection padding a constant channel stays constant, so its contribution is the
  // per-output bias (sum over the 3x3 taps of its weights) . c. Exact, and it saves the
  // convolution over the tiled channels.
  torch::Tensor ForwardWithConstant(const torch::Tensor& x, const torch::Tensor& constant) {
    return ForwardPaddedWithConstant(ReflectPad1(x), constant);
  }
  torch::Tensor ForwardPaddedWithConstant(const torch::Tensor& padded,
                                          const torch::Tensor& constant) {
    const int64_t c = padded.size(1);
    const torch::Tensor& w = conv_->weight;
    const torch::Tensor y = torch::conv2d(padded, w.narrow(1, 0, c), conv_->bias);
    const torch::Tensor tap_sum = w.narrow(1, c, w.size(1) - c).sum({2, 3});  // [out, C_c]
    return y + torch::matmul(constant, tap_sum.t()).unsqueeze(2).unsqueeze(3);
  }

 private:
  torch::nn::Conv2d conv_;
};
TORCH_MODULE(Conv3x3);

}  // namespace devo::net
