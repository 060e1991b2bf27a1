#include "core/net/pose_net.h"

namespace devo::net {
namespace nn = torch::nn;

PoseDecoderImpl::PoseDecoderImpl(int64_t encoder_channels) {
  net_->push_back(nn::Conv2d(nn::Conv2dOptions(encoder_channels, 256, 1)));
  net_->push_back(nn::Conv2d(nn::Conv2dOptions(256, 256, 3).padding(1)));
  net_->push_back(nn::Conv2d(nn::Conv2dOptions(256, 256, 3).padding(1)));
  net_->push_back(nn::Conv2d(nn::Conv2dOptions(256, 8, 1)));
  register_module("net", net_);
}

PoseOutput PoseDecoderImpl::forward(const torch::Tensor& last_feature) {
  torch::Tensor x = last_feature;
  for (size_t i = 0; i < 3; ++i) {
    auto* conv = net_[i]->as<nn::Conv2d>();
    if (PackedConv::Usable(x)) {
      x = packed_[i].Run(x, *conv, ConvActivation::kRelu);
    } else {
      x = torch::relu(conv->forward(x));
    }
  }
  x = net_[3]->as<nn::Conv2d>()->forward(x).mean({2, 3}) * 0.01;  // [B, 8]
  PoseOutput out;
  out.axis_angle = x.narrow(1, 0, 3);
  out.translation = x.narrow(1, 3, 3);
  out.a = torch::exp(x.select(1, 6));
  out.b = x.select(1, 7);
  return out;
}

void PoseDecoderImpl::SetInitialTranslation(double tx, double ty, double tz) {
  torch::NoGradGuard no_grad;
  torch::Tensor bias = net_[3]->as<nn::Conv2d>()->bias;
  // The head's output is scaled by 0.01 (forward), so the bias is the translation x 100.
  bias[3].fill_(tx / 0.01);
  bias[4].fill_(ty / 0.01);
  bias[5].fill_(tz / 0.01);
}

torch::Tensor AxisAngleToMatrix(const torch::Tensor& v) {
  const torch::Tensor angle = v.norm(2, 1, true);  // [B, 1]
  const torch::Tensor axis = v / (angle + 1e-7);   // [B, 3]
  const torch::Tensor c = torch::cos(angle).unsqueeze(2), s = torch::sin(angle).unsqueeze(2);
  const torch::Tensor x = axis.select(1, 0), y = axis.select(1, 1), z = axis.select(1, 2);
  const torch::Tensor zero = torch::zeros_like(x);
  const torch::Tensor skew =
      torch::stack({zero, -z, y, z, zero, -x, -y, x, zero}, 1).view({-1, 3, 3});
  const torch::Tensor outer = axis.unsqueeze(2) * axis.unsqueeze(1);
  const torch::Tensor eye = torch::eye(3, v.options()).unsqueeze(0);
  return c * eye + (1.0 - c) * outer + s * skew;
}

torch::Tensor TransformFromParameters(const torch::Tensor& axis_angle,
                                      const torch::Tensor& translation, bool invert) {
  const int64_t b = axis_angle.size(0);
  torch::Tensor r = AxisAngleToMatrix(axis_angle);
  torch::Tensor t = translation;
  if (invert) {
    r = r.transpose(1, 2);
    t = -torch::bmm(r, translation.unsqueeze(2)).squeeze(2);  // R^T T(-t)
  }
  const torch::Tensor top = torch::cat({r, t.unsqueeze(2)}, 2);  // [B, 3, 4]
  const torch::Tensor bottom =
      torch::tensor({0.0, 0.0, 0.0, 1.0}, axis_angle.options()).view({1, 1, 4}).expand({b, 1, 4});
  return torch::cat({top, bottom}, 1);
}

}  // namespace devo::net
