#include "core/net/devnet.h"

#include "core/net/inference_ops.h"

#include <stdexcept>

namespace devo::net {

void DevNetConfig::Validate() const {
  auto bad = [](const std::string& what) { throw std::invalid_argument(what); };
  if (depth_layers != 18 && depth_layers != 50) bad("depth_layers must be 18 or 50");
  if (pose_layers != 18 && pose_layers != 50) bad("pose_layers must be 18 or 50");
  if (planes < 2 || planes > 256) bad("planes must be 2..256");
  if (height < 32 || width < 32 || height % 32 != 0 || width % 32 != 0) {
    bad("height and width must be positive multiples of 32");
  }
  if (!(min_depth_m > 0.0 && max_depth_m > min_depth_m)) bad("need 0 < min_depth_m < max_depth_m");
  if (embedding_frequencies < 0 || embedding_frequencies > 10)
    bad("embedding_frequencies must be 0..10");
  if (decoder != "paper" && decoder != "released") bad("decoder must be paper or released");
}

DevNetImpl::DevNetImpl(const DevNetConfig& config) : config_(config) {
  config.Validate();
  depth_encoder = register_module("depth_encoder", ResnetEncoder(config.depth_layers, 1));
  if (config.decoder == "released") {
    released_decoder = register_module("depth_decoder",
                                       ReleasedDecoder(depth_encoder->num_ch_enc(), config.planes));
  } else {
    depth_decoder = register_module(
        "depth_decoder", DensityDecoder(depth_encoder->num_ch_enc(),
                                        DecoderOptions{config.planes, config.embedding_frequencies,
                                                       config.softplus_density}));
  }
  pose_encoder = register_module("pose_encoder", ResnetEncoder(config.pose_layers, 2));
  pose_decoder = register_module("pose_decoder", PoseDecoder(pose_encoder->num_ch_enc().back()));
  ray_cache_.resize(4);
  ray_cache_key_.resize(4, {0, 0, 0, 0});
}

torch::Tensor DevNetImpl::RayFactors(int scale, double fx, double fy, double cx, double cy) {
  const double f = 1.0 / static_cast<double>(1 << scale);
  const std::array<double, 4> key{fx, fy, cx, cy};
  auto& cached = ray_cache_[static_cast<size_t>(scale)];
  if (!cached.defined() || ray_cache_key_[static_cast<size_t>(scale)] != key) {
    // Intrinsics of the scale-s image: pixel centres of the coarse grid map to
    // u_s = (u + 0.5) f - 0.5.
    cached = RayLengthFactors(fx * f, fy * f, (cx + 0.5) * f - 0.5, (cy + 0.5) * f - 0.5,
                              config_.height >> scale, config_.width >> scale);
    ray_cache_key_[static_cast<size_t>(scale)] = key;
  }
  return cached;
}

DepthOutputs DevNetImpl::PredictDepth(const torch::Tensor& images, const Planes& planes, double fx,
                                      double fy, double cx, double cy, bool all_scales) {
  return Render(images, planes, all_scales, [&](int s) { return RayFactors(s, fx, fy, cx, cy); });
}

DepthOutputs DevNetImpl::PredictDepth(const torch::Tensor& images, const Planes& planes,
                                      const torch::Tensor& k, bool all_scales) {
  TORCH_CHECK(k.dim() == 3 && k.size(0) == images.size(0) && k.size(1) == 3 && k.size(2) == 3,
              "intrinsics must be [B, 3, 3], one per image");
  const torch::Tensor kd = k.to(torch::kFloat64).contiguous();
  const auto* p = kd.data_ptr<double>();
  const int64_t b = k.size(0);
  bool same = true;
  for (int64_t i = 1; i < b && same; ++i) {
    for (int j = 0; j < 9; ++j) same = same && p[i * 9 + j] == p[j];
  }
  if (same) return PredictDepth(images, planes, p[0], p[4], p[2], p[5], all_scales);
  return Render(images, planes, all_scales, [&](int s) {
    const double f = 1.0 / static_cast<double>(1 << s);
    std::vector<torch::Tensor> per;
    per.reserve(static_cast<size_t>(b));
    for (int64_t i = 0; i < b; ++i) {
      const double* ki = p + i * 9;
      per.push_back(RayLengthFactors(ki[0] * f, ki[4] * f, (ki[2] + 0.5) * f - 0.5,
                                     (ki[5] + 0.5) * f - 0.5, config_.height >> s,
                                     config_.width >> s));
    }
    return torch::cat(per, 0);  // [B, 1, h, w]
  });
}

DepthOutputs DevNetImpl::Render(const torch::Tensor& images, const Planes& planes, bool all_scales,
                                const std::function<torch::Tensor(int)>& rays) {
  DepthOutputs out;
  out.planes = planes;
  const auto features = depth_encoder->forward(images);
  const int scales = all_scales ? 4 : 1;
  out.sigma = released_decoder ? released_decoder->forward(features)
                               : depth_decoder->ForwardScales(features, planes.disparity, scales);
  out.sigma.resize(static_cast<size_t>(scales));
  for (int s = 0; s < scales; ++s) {
    const torch::Tensor& sigma = out.sigma[static_cast<size_t>(s)];
    const torch::Tensor ray = rays(s);
    // Inference (no autograd, channels-last): depth and uncertainty in one pass, no weights.
    out.render.push_back(FusedInferencePath(sigma) && ray.size(0) == 1
                             ? RenderDepthInference(sigma, planes.depth, ray, config_.render)
                             : RenderDepth(sigma, planes.depth, ray, config_.render));
  }
  return out;
}

void DevNetImpl::FoldBatchNorm() {
  depth_encoder->FoldBatchNorm();
  pose_encoder->FoldBatchNorm();
}

torch::nn::Module& DevNetImpl::decoder_module() {
  if (released_decoder) return *released_decoder;
  return *depth_decoder;
}

PoseOutput DevNetImpl::PredictPose(const torch::Tensor& pair) {
  return pose_decoder->forward(pose_encoder->forward(pair).back());
}

void ToChannelsLast(torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  for (auto& p : module.parameters()) {
    if (p.dim() == 4) p.set_data(p.contiguous(torch::MemoryFormat::ChannelsLast));
  }
}

int64_t CountParameters(const torch::nn::Module& module) {
  int64_t n = 0;
  for (const auto& p : module.parameters()) n += p.numel();
  return n;
}

}  // namespace devo::net
