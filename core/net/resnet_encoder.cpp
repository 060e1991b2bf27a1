#include "core/net/resnet_encoder.h"

#include "core/net/batch_norm.h"
#include "core/net/inference_ops.h"

#include <stdexcept>

namespace devo::net {
namespace nn = torch::nn;
namespace {

nn::Conv2d Conv(int64_t in, int64_t out, int64_t k, int64_t stride, int64_t pad) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, k).stride(stride).padding(pad).bias(false));
}

nn::Sequential Downsample(int64_t in, int64_t out, int64_t stride) {
  if (stride == 1 && in == out) return nullptr;
  nn::Sequential s;
  s->push_back(Conv(in, out, 1, stride, 0));
  s->push_back(BatchNorm2d(out));
  return s;
}

template <typename Block>
nn::Sequential MakeLayer(int64_t* in, int64_t planes, int blocks, int64_t stride) {
  nn::Sequential layer;
  layer->push_back(Block(*in, planes, stride));
  *in = planes * Block::Impl::kExpansion;
  for (int i = 1; i < blocks; ++i) layer->push_back(Block(*in, planes, 1));
  return layer;
}

// Kaiming-normal convolutions (fan_out), unit BatchNorm: torchvision's initialisation.
void InitWeights(nn::Module& m) {
  for (auto& sub : m.modules(/*include_self=*/false)) {
    if (auto* c = sub->as<nn::Conv2d>()) {
      nn::init::kaiming_normal_(c->weight, 0.0, torch::kFanOut, torch::kReLU);
    } else if (auto* b = sub->as<BatchNorm2d>()) {
      nn::init::ones_(b->weight);
      nn::init::zeros_(b->bias);
    }
  }
}

// conv <- bn(conv) in eval mode (see the header).
void FoldInto(nn::Conv2d conv,  // NOLINT(performance-unnecessary-value-param): a shared handle
              const BatchNorm2dImpl& bn) {
  TORCH_CHECK(!bn.is_training(), "BatchNorm can be folded in eval mode only");
  torch::NoGradGuard no_grad;
  const torch::Tensor scale = bn.weight / torch::sqrt(bn.running_var + bn.eps);
  const torch::Tensor bias = conv->bias.defined() ? conv->bias : torch::zeros_like(scale);
  conv->weight.mul_(scale.view({-1, 1, 1, 1}));
  conv->bias = bn.bias + (bias - bn.running_mean) * scale;  // not registered: not saved
}

// The downsample branch: conv then BatchNorm, or the conv alone once folded.
torch::Tensor Shortcut(nn::Sequential& downsample, bool folded, const torch::Tensor& x) {
  if (!downsample) return x;
  return folded ? downsample[0]->as<nn::Conv2d>()->forward(x) : downsample->forward(x);
}

// The downsample branch of a folded block, packed.
torch::Tensor PackedShortcut(nn::Sequential& downsample, PackedConv& packed,
                             const torch::Tensor& x) {
  if (!downsample) return x;
  return packed.Run(x, *downsample[0]->as<nn::Conv2d>(), ConvActivation::kNone);
}

void FoldDownsample(nn::Sequential& downsample) {
  if (downsample) {
    FoldInto(nn::Conv2d(std::dynamic_pointer_cast<nn::Conv2dImpl>(downsample[0])),
             *downsample[1]->as<BatchNorm2dImpl>());
  }
}

}  // namespace

BasicBlockImpl::BasicBlockImpl(int64_t in, int64_t planes, int64_t stride)
    : conv1_(register_module("conv1", Conv(in, planes, 3, stride, 1))),
      conv2_(register_module("conv2", Conv(planes, planes, 3, 1, 1))),
      bn1_(register_module("bn1", BatchNorm2d(planes))),
      bn2_(register_module("bn2", BatchNorm2d(planes))) {
  if (auto d = Downsample(in, planes * kExpansion, stride))
    downsample_ = register_module("downsample", d);
}

torch::Tensor BasicBlockImpl::forward(const torch::Tensor& x) {
  if (folded_ && PackedConv::Usable(x)) {
    const torch::Tensor shortcut = PackedShortcut(downsample_, packed_down_, x);
    return packed2_.Run(packed1_.Run(x, *conv1_, ConvActivation::kRelu), *conv2_,
                        ConvActivation::kRelu, shortcut);
  }
  if (folded_) {
    return conv2_(conv1_(x).relu_()).add_(Shortcut(downsample_, true, x)).relu_();
  }
  torch::Tensor out = torch::relu(bn1_(conv1_(x)));
  out = bn2_(conv2_(out));
  return torch::relu(out + Shortcut(downsample_, false, x));
}

void BasicBlockImpl::FoldBatchNorm() {
  if (folded_) return;
  FoldInto(conv1_, *bn1_);
  FoldInto(conv2_, *bn2_);
  FoldDownsample(downsample_);
  folded_ = true;
}

BottleneckImpl::BottleneckImpl(int64_t in, int64_t planes, int64_t stride)
    : conv1_(register_module("conv1", Conv(in, planes, 1, 1, 0))),
      conv2_(register_module("conv2", Conv(planes, planes, 3, stride, 1))),
      conv3_(register_module("conv3", Conv(planes, planes * kExpansion, 1, 1, 0))),
      bn1_(register_module("bn1", BatchNorm2d(planes))),
      bn2_(register_module("bn2", BatchNorm2d(planes))),
      bn3_(register_module("bn3", BatchNorm2d(planes * kExpansion))) {
  if (auto d = Downsample(in, planes * kExpansion, stride))
    downsample_ = register_module("downsample", d);
}

torch::Tensor BottleneckImpl::forward(const torch::Tensor& x) {
  if (folded_ && PackedConv::Usable(x)) {
    const torch::Tensor shortcut = PackedShortcut(downsample_, packed_down_, x);
    const torch::Tensor y = packed2_.Run(packed1_.Run(x, *conv1_, ConvActivation::kRelu), *conv2_,
                                         ConvActivation::kRelu);
    return packed3_.Run(y, *conv3_, ConvActivation::kRelu, shortcut);
  }
  if (folded_) {
    return conv3_(conv2_(conv1_(x).relu_()).relu_()).add_(Shortcut(downsample_, true, x)).relu_();
  }
  torch::Tensor out = torch::relu(bn1_(conv1_(x)));
  out = torch::relu(bn2_(conv2_(out)));
  out = bn3_(conv3_(out));
  return torch::relu(out + Shortcut(downsample_, false, x));
}

void BottleneckImpl::FoldBatchNorm() {
  if (folded_) return;
  FoldInto(conv1_, *bn1_);
  FoldInto(conv2_, *bn2_);
  FoldInto(conv3_, *bn3_);
  FoldDownsample(downsample_);
  folded_ = true;
}

ResNetTrunkImpl::ResNetTrunkImpl(int layers, int input_channels) {
  conv1 = register_module("conv1", Conv(input_channels, 64, 7, 2, 3));
  bn1 = register_module("bn1", BatchNorm2d(64));
  int64_t in = 64;
  if (layers == 18) {
    layer1 = register_module("layer1", MakeLayer<BasicBlock>(&in, 64, 2, 1));
    layer2 = register_module("layer2", MakeLayer<BasicBlock>(&in, 128, 2, 2));
    layer3 = register_module("layer3", MakeLayer<BasicBlock>(&in, 256, 2, 2));
    layer4 = register_module("layer4", MakeLayer<BasicBlock>(&in, 512, 2, 2));
  } else if (layers == 50) {
    layer1 = register_module("layer1", MakeLayer<Bottleneck>(&in, 64, 3, 1));
    layer2 = register_module("layer2", MakeLayer<Bottleneck>(&in, 128, 4, 2));
    layer3 = register_module("layer3", MakeLayer<Bottleneck>(&in, 256, 6, 2));
    layer4 = register_module("layer4", MakeLayer<Bottleneck>(&in, 512, 3, 2));
  } else {
    throw std::invalid_argument("ResNet layers must be 18 or 50");
  }
  InitWeights(*this);
}

void ResNetTrunkImpl::FoldBatchNorm() {
  if (folded_) return;
  FoldInto(conv1, *bn1);
  for (const auto& layer : {layer1, layer2, layer3, layer4}) {
    for (const auto& block : layer->children()) {
      if (auto* b = block->as<BasicBlock>()) b->FoldBatchNorm();
      if (auto* b = block->as<Bottleneck>()) b->FoldBatchNorm();
    }
  }
  folded_ = true;
}

std::vector<torch::Tensor> ResNetTrunkImpl::forward(const torch::Tensor& x) {
  std::vector<torch::Tensor> f;
  if (folded_ && PackedConv::Usable(x)) {
    f.push_back(packed_conv1_.Run(x, *conv1, ConvActivation::kRelu));
  } else {
    f.push_back(folded_ ? conv1(x).relu_() : torch::relu(bn1(conv1(x))));
  }
  f.push_back(layer1->forward(MaxPool3x3Stride2(f.back())));
  f.push_back(layer2->forward(f.back()));
  f.push_back(layer3->forward(f.back()));
  f.push_back(layer4->forward(f.back()));
  return f;
}

ResnetEncoderImpl::ResnetEncoderImpl(int layers, int input_images)
    : encoder_(register_module("encoder", ResNetTrunk(layers, 3 * input_images))) {
  num_ch_enc_ = layers == 18 ? std::vector<int64_t>{64, 64, 128, 256, 512}
                             : std::vector<int64_t>{64, 256, 512, 1024, 2048};
}

std::vector<torch::Tensor> ResnetEncoderImpl::forward(const torch::Tensor& images) {
  return encoder_->forward((images - 0.45) / 0.225);
}

}  // namespace devo::net
