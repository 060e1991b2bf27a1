// The density decoder of DevNet's released code (networks_dev/depth_decoder.py), offered as
// an option beside the paper's Monodepth2-based decoder (see ../shared/docs/devnet-spec.md,
// section 3): per stage a 1x1 reduction of the skip feature ("reduce"), concatenation with
// 0.5 x the upsampled previous stage and 0.1 x its densities, a reflection-padded 3x3 conv
// ("iconv"), LeakyReLU(0.01), channel attention + 3x3 zero-padded conv ("merge"), and a
// ReLU density head ("disp"); dropout 0.5 on f3 and f4 while training; no plane embedding.
// The parameter names follow the spec's list; they have not been checked against the
// released .pth files (none can be downloaded here).
#pragma once

#include <torch/torch.h>

#include <vector>

namespace devo::net {

class ReleasedDecoderImpl : public torch::nn::Module {
 public:
  ReleasedDecoderImpl(const std::vector<int64_t>& num_ch_enc, int64_t planes);
  /// Densities at scales 0..3, [B, K, H / 2^s, W / 2^s] (the plane disparities are not an
  /// input of this decoder: its planes are fixed by training).
  std::vector<torch::Tensor> forward(const std::vector<torch::Tensor>& features);

 private:
  int64_t planes_;
  torch::nn::ModuleList reduce_, iconv_, merge_, disp_;
};
TORCH_MODULE(ReleasedDecoder);

}  // namespace devo::net
