// A convolution for inference run by oneDNN (the library LibTorch's own CPU convolutions call)
// with its weights reordered once, when first used or changed, into the blocked layout
// oneDNN's kernel asks for, and with what follows the convolution fused into its output
// pass: a residual addition and ReLU (ResNet blocks), ELU (the decoder), ReLU + 1e-8 (the
// density head). LibTorch 1.13 reorders the weights on every call (measured here: a 512-channel
// 3x3 convolution at 6x20 takes 2.46 ms through torch::conv2d, 1.39 ms with packed weights) and
// runs each activation as a pass of its own.
// For channels-last float tensors without autograd only (FusedInferencePath); callers keep the
// LibTorch path for everything else. Torch-facing: core/net only.
#pragma once

#include <torch/torch.h>

#include <memory>

namespace devo::net {

enum class ConvActivation { kNone, kRelu, kElu, kReluPlusEpsilon /* relu(y) + 1e-8 */ };

class PackedConv {
 public:
  PackedConv();
  ~PackedConv();
  /// Copies start with nothing packed (the packed state belongs to one module).
  PackedConv(const PackedConv&);
  PackedConv& operator=(const PackedConv&);

  /// activation(conv2d(x, weight, bias, stride, padding) + residual). x: channels-last float
  /// [B, C, H, W]; weight [O, C, kh, kw] (any layout; repacked when it is another tensor or
  /// changed in place); bias [O] or undefined; residual: undefined or channels-last
  /// [B, O, H', W']. Returns a channels-last tensor.
  torch::Tensor Run(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                    int64_t stride, int64_t padding, ConvActivation activation,
                    const torch::Tensor& residual = {});

  /// Run with `conv`'s weight, bias, stride and padding (square, as every devo convolution).
  torch::Tensor Run(const torch::Tensor& x, const torch::nn::Conv2dImpl& conv,
                    ConvActivation activation, const torch::Tensor& residual = {});

  /// True when the inputs can take Run (channels-last float, no autograd).
  static bool Usable(const torch::Tensor& x, const torch::Tensor& residual = {});

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace devo::net
