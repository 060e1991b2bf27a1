// The paper's DevNet depth decoder: Monodepth2's decoder (channels 16, 32, 64, 128, 256, ELU
// conv blocks with reflection padding, nearest upsampling, skip connections) whose four
// output heads give K plane densities instead of one disparity, with the planes' NeRF-style
// embedding e(q) (q the normalised plane disparity: q, sin(2^l pi q), cos(2^l pi q) for
// l < L) tiled and concatenated with the skip features.
// Parameter names follow Monodepth2 ("decoder.<i>.conv.conv.weight", heads decoder.10-13).
#pragma once

#include <torch/torch.h>

#include <vector>

namespace devo::net {

struct DecoderOptions {
  int64_t planes = 24;
  int64_t embedding_frequencies = 3;  ///< L: E = 1 + 2 L channels per plane (0: no embedding)
  bool softplus_density = false;      ///< softplus instead of the released code's ReLU
  /// Compute the tiled embedding channels' convolution as the per-channel bias it equals
  /// (exact; the tiled tensor is never built). false: concatenate as written.
  bool fuse_embedding = true;
};

class DensityDecoderImpl : public torch::nn::Module {
 public:
  DensityDecoderImpl(const std::vector<int64_t>& num_ch_enc, const DecoderOptions& options);
  /// `features` from the encoder, `plane_disparity` [B, K] in [0, 1]. Returns the densities
  /// at scales 0..3: [B, K, H / 2^s, W / 2^s], >= 0.
  std::vector<torch::Tensor> forward(const std::vector<torch::Tensor>& features,
                                     const torch::Tensor& plane_disparity);
  /// The densities at scales 0..scales-1 only (inference needs scale 0): the other heads are
  /// not run.
  std::vector<torch::Tensor> ForwardScales(const std::vector<torch::Tensor>& features,
                                           const torch::Tensor& plane_disparity, int scales);
  const DecoderOptions& options() const { return options_; }
  /// The embedding e(q): [B, K * E].
  torch::Tensor Embed(const torch::Tensor& plane_disparity) const;

 private:
  DecoderOptions options_;
  torch::nn::ModuleList decoder_;
  std::vector<int64_t> num_ch_enc_;
};
TORCH_MODULE(DensityDecoder);

}  // namespace devo::net
