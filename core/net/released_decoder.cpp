#include "core/net/released_decoder.h"

#include "core/net/layers.h"

namespace devo::net {
namespace nn = torch::nn;
namespace {

torch::Tensor Lrelu(const torch::Tensor& x) { return torch::leaky_relu(x, 0.01); }

// Channel attention (squeeze-excitation: GAP, fc c -> c/16, ReLU, fc -> c, sigmoid) then a
// 3x3 zero-padded conv with ReLU ("ca.fc.0", "ca.fc.2", "conv_se").
class AttentionMergeImpl : public nn::Module {
 public:
  AttentionMergeImpl(int64_t in, int64_t out) {
    const int64_t hidden = std::max<int64_t>(in / 16, 1);
    auto ca = std::make_shared<nn::Module>();
    fc_ = nn::Sequential(nn::Linear(nn::LinearOptions(in, hidden).bias(false)), nn::ReLU(),
                         nn::Linear(nn::LinearOptions(hidden, in).bias(false)));
    ca->register_module("fc", fc_);
    register_module("ca", ca);
    conv_ = register_module("conv_se", nn::Conv2d(nn::Conv2dOptions(in, out, 3).padding(1)));
  }
  torch::Tensor forward(const torch::Tensor& x) {
    const torch::Tensor w = torch::sigmoid(fc_->forward(x.mean({2, 3})));
    return torch::relu(conv_(x * w.unsqueeze(2).unsqueeze(3)));
  }

 private:
  nn::Sequential fc_{nullptr};
  nn::Conv2d conv_{nullptr};
};
TORCH_MODULE(AttentionMerge);

// Density head: "0.conv" (a Conv3x3 inside a one-element sequence), ReLU.
nn::Sequential Head(int64_t in, int64_t out) { return nn::Sequential(Conv3x3(in, out)); }

}  // namespace

ReleasedDecoderImpl::ReleasedDecoderImpl(const std::vector<int64_t>& num_ch_enc, int64_t planes)
    : planes_(planes) {
  // Stage 4 reduces f4 to 512, stages 3..0 reduce their skip feature to 256.
  for (int i = 4; i >= 0; --i) {
    const int64_t red = i == 4 ? 512 : 256;
    reduce_->push_back(
        nn::Conv2d(nn::Conv2dOptions(num_ch_enc[static_cast<size_t>(i)], red, 1).bias(false)));
    const int64_t in = i == 4 ? 512 : 256 + 256 + planes;
    const int64_t out = i == 0 ? planes : 256;
    iconv_->push_back(Conv3x3(in, out));
    merge_->push_back(AttentionMerge(out, out));
    disp_->push_back(Head(out, planes));
  }
  register_module("reduce", reduce_);
  register_module("iconv", iconv_);
  register_module("merge", merge_);
  register_module("disp", disp_);
}

std::vector<torch::Tensor> ReleasedDecoderImpl::forward(
    const std::vector<torch::Tensor>& features) {
  TORCH_CHECK(features.size() == 5, "five encoder features expected");
  std::vector<torch::Tensor> f = features;
  if (is_training()) {
    f[4] = torch::dropout(f[4], 0.5, true);
    f[3] = torch::dropout(f[3], 0.5, true);
  }
  std::vector<torch::Tensor> sigma(4);
  torch::Tensor x, prev_sigma;
  for (int n = 0; n < 5; ++n) {
    const int i = 4 - n;
    torch::Tensor in =
        reduce_[static_cast<size_t>(n)]->as<nn::Conv2d>()->forward(f[static_cast<size_t>(i)]);
    if (n > 0) in = torch::cat({in, 0.5 * x, 0.1 * prev_sigma}, 1);
    x = Lrelu(iconv_[static_cast<size_t>(n)]->as<Conv3x3>()->forward(in));
    x = Lrelu(merge_[static_cast<size_t>(n)]->as<AttentionMerge>()->forward(x));
    x = torch::upsample_nearest2d(x, {x.size(2) * 2, x.size(3) * 2});
    prev_sigma =
        torch::relu(disp_[static_cast<size_t>(n)]->as<nn::Sequential>()->forward(x)) + 1e-8;
    if (i < 4) sigma[static_cast<size_t>(i)] = prev_sigma;
  }
  return sigma;
}

}  // namespace devo::net
