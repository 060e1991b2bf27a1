#include "core/net/depth_decoder.h"

#include "core/net/layers.h"

#include <cmath>

namespace devo::net {
namespace nn = torch::nn;
namespace {

const std::vector<int64_t> kDecoderChannels = {16, 32, 64, 128, 256};

// Monodepth2's ConvBlock: Conv3x3 ("conv") then ELU (fused into the convolution at inference).
class ConvBlockImpl : public nn::Module {
 public:
  ConvBlockImpl(int64_t in, int64_t out) : conv_(register_module("conv", Conv3x3(in, out))) {}
  torch::Tensor forward(const torch::Tensor& x) { return conv_->Forward(x, ConvActivation::kElu); }
  torch::Tensor ForwardWithConstant(const torch::Tensor& x, const torch::Tensor& constant) {
    return conv_->ForwardWithConstant(x, constant, ConvActivation::kElu);
  }
  torch::Tensor ForwardPadded(const torch::Tensor& padded) {
    return conv_->ForwardPadded(padded, ConvActivation::kElu);
  }
  torch::Tensor ForwardPaddedWithConstant(const torch::Tensor& padded,
                                          const torch::Tensor& constant) {
    return conv_->ForwardPaddedWithConstant(padded, constant, ConvActivation::kElu);
  }

 private:
  Conv3x3 conv_;
};
TORCH_MODULE(ConvBlock);

}  // namespace

DensityDecoderImpl::DensityDecoderImpl(const std::vector<int64_t>& num_ch_enc,
                                       const DecoderOptions& options)
    : options_(options), num_ch_enc_(num_ch_enc) {
  const int64_t embed = options.embedding_frequencies > 0
                            ? options.planes * (1 + 2 * options.embedding_frequencies)
                            : 0;
  // Order as Monodepth2's OrderedDict: (upconv 4 0), (upconv 4 1), ..., (upconv 0 1), then
  // the heads (dispconv 0..3).
  for (int i = 4; i >= 0; --i) {
    const int64_t in0 = i == 4 ? num_ch_enc.back() : kDecoderChannels[static_cast<size_t>(i) + 1];
    decoder_->push_back(ConvBlock(in0, kDecoderChannels[static_cast<size_t>(i)]));
    int64_t in1 = kDecoderChannels[static_cast<size_t>(i)];
    if (i > 0) in1 += num_ch_enc[static_cast<size_t>(i - 1)] + embed;
    decoder_->push_back(ConvBlock(in1, kDecoderChannels[static_cast<size_t>(i)]));
  }
  for (int s = 0; s < 4; ++s)
    decoder_->push_back(Conv3x3(kDecoderChannels[static_cast<size_t>(s)], options.planes));
  register_module("decoder", decoder_);
}

torch::Tensor DensityDecoderImpl::Embed(const torch::Tensor& q) const {
  std::vector<torch::Tensor> parts{q};
  for (int64_t l = 0; l < options_.embedding_frequencies; ++l) {
    const double f = std::pow(2.0, static_cast<double>(l)) * M_PI;
    parts.push_back(torch::sin(f * q));
    parts.push_back(torch::cos(f * q));
  }
  return torch::cat(parts, 1);  // [B, K * E]
}

std::vector<torch::Tensor> DensityDecoderImpl::forward(const std::vector<torch::Tensor>& features,
                                                       const torch::Tensor& plane_disparity) {
  return ForwardScales(features, plane_disparity, 4);
}

std::vector<torch::Tensor> DensityDecoderImpl::ForwardScales(
    const std::vector<torch::Tensor>& features, const torch::Tensor& plane_disparity, int scales) {
  TORCH_CHECK(features.size() == 5, "five encoder features expected");
  TORCH_CHECK(plane_disparity.size(1) == options_.planes, "plane count differs from the decoder's");
  TORCH_CHECK(scales >= 1 && scales <= 4, "scales must be 1..4");
  const bool embed = options_.embedding_frequencies > 0;
  const torch::Tensor e = embed ? Embed(plane_disparity) : torch::Tensor();
  std::vector<torch::Tensor> sigma(static_cast<size_t>(scales));
  torch::Tensor x = features[4];
  size_t m = 0;
  for (int i = 4; i >= 0; --i) {
    x = decoder_[m++]->as<ConvBlock>()->forward(x);
    auto* block = decoder_[m++]->as<ConvBlock>();
    const torch::Tensor skip = i > 0 ? features[static_cast<size_t>(i - 1)] : torch::Tensor();
    if (FusedInferencePath(x) && (!embed || i == 0 || options_.fuse_embedding)) {
      // Upsampling, skip and padding written once (inference, channels-last).
      const torch::Tensor padded = UpsampleConcatReflectPad(x, skip);
      x = embed && i > 0 ? block->ForwardPaddedWithConstant(padded, e)
                         : block->ForwardPadded(padded);
    } else {
      x = torch::upsample_nearest2d(x, {x.size(2) * 2, x.size(3) * 2});
      if (i > 0) {
        x = torch::cat({x, skip}, 1);
        if (embed && options_.fuse_embedding) {
          x = block->ForwardWithConstant(x, e);
        } else {
          if (embed) {
            x = torch::cat(
                {x,
                 e.view({e.size(0), e.size(1), 1, 1}).expand({-1, -1, skip.size(2), skip.size(3)})},
                1);
          }
          x = block->forward(x);
        }
      } else {
        x = block->forward(x);
      }
    }
    if (i < scales) {
      auto* head = decoder_[static_cast<size_t>(10 + i)]->as<Conv3x3>();
      sigma[static_cast<size_t>(i)] = options_.softplus_density
                                          ? torch::softplus(head->forward(x))
                                          : head->Forward(x, ConvActivation::kReluPlusEpsilon);
    }
  }
  return sigma;
}

}  // namespace devo::net
