#include "core/net/packed_conv.h"

#include <ATen/record_function.h>
#include <oneapi/dnnl/dnnl.hpp>

#include <array>
#include <mutex>
#include <vector>

#include "core/net/inference_ops.h"
#include "core/net/onednn_engine.h"

namespace devo::net {
namespace {

using dnnl::memory;
using Dims = memory::dims;
constexpr auto kF32 = memory::data_type::f32;
constexpr auto kNhwc = torch::MemoryFormat::ChannelsLast;

Dims DimsOf(const torch::Tensor& t) { return Dims(t.sizes().begin(), t.sizes().end()); }

}  // namespace

struct PackedConv::State {
  std::mutex mutex;
  // What the primitive and the packed weights were made for.
  torch::Tensor weight_source;  // kept: its storage cannot be reused by another tensor
  int64_t weight_version = -2;
  std::array<int64_t, 4> input{};
  int64_t stride = 0, padding = 0;
  ConvActivation activation = ConvActivation::kNone;
  bool has_bias = false, has_residual = false;
  // What oneDNN runs.
  dnnl::convolution_forward primitive;
  memory packed_weights;
  memory::desc src_md, dst_md, bias_md;  // the residual has the output's
  Dims dst_dims;
};

PackedConv::PackedConv() : state_(std::make_unique<State>()) {}
PackedConv::~PackedConv() = default;
PackedConv::PackedConv(const PackedConv& /*other*/) : state_(std::make_unique<State>()) {}
PackedConv& PackedConv::operator=(const PackedConv& other) {
  if (this != &other) state_ = std::make_unique<State>();
  return *this;
}

torch::Tensor PackedConv::Run(const torch::Tensor& x, const torch::nn::Conv2dImpl& conv,
                              ConvActivation activation, const torch::Tensor& residual) {
  return Run(x, conv.weight, conv.bias, conv.options.stride()->at(0),
             c10::get<torch::ExpandingArray<2>>(conv.options.padding())->at(0), activation,
             residual);
}

bool PackedConv::Usable(const torch::Tensor& x, const torch::Tensor& residual) {
  return FusedInferencePath(x) && (!residual.defined() || FusedInferencePath(residual));
}

torch::Tensor PackedConv::Run(const torch::Tensor& x, const torch::Tensor& weight,
                              const torch::Tensor& bias, int64_t stride, int64_t padding,
                              ConvActivation activation, const torch::Tensor& residual) {
  TORCH_CHECK(Usable(x, residual), "PackedConv takes channels-last float tensors without autograd");
  TORCH_CHECK(
      weight.dim() == 4 && weight.size(1) == x.size(1) && weight.scalar_type() == torch::kFloat32,
      "PackedConv: weight [O, C, kh, kw] float with C = the input's channels");
  const int64_t out_c = weight.size(0), kh = weight.size(2), kw = weight.size(3);
  const int64_t ho = (x.size(2) + 2 * padding - kh) / stride + 1;
  const int64_t wo = (x.size(3) + 2 * padding - kw) / stride + 1;
  TORCH_CHECK(ho > 0 && wo > 0, "PackedConv: the input is smaller than the kernel");
  const torch::Tensor b = bias.defined() ? bias.to(torch::kFloat32).contiguous() : torch::Tensor();
  TORCH_CHECK(!b.defined() || b.numel() == out_c, "PackedConv: bias must have O elements");
  TORCH_CHECK(
      !residual.defined() || residual.sizes() == torch::IntArrayRef({x.size(0), out_c, ho, wo}),
      "PackedConv: the residual must have the output's shape");

  // Seen by LibTorch's profiler callbacks as "devo::packed_conv" with inputs (x, weight) and
  // the output, as aten::conv2d is (bench/net_bench counts FLOPs and times from them).
  std::vector<c10::IValue> record_inputs;
  at::RecordFunction record(at::RecordScope::FUNCTION);
  if (record.isActive()) {
    if (record.needsInputs()) {
      record_inputs = {x, weight};
      record.before("devo::packed_conv",
                    c10::ArrayRef<const c10::IValue>(record_inputs.data(), record_inputs.size()));
    } else {
      record.before("devo::packed_conv");
    }
  }

  State& s = *state_;
  const std::lock_guard<std::mutex> lock(s.mutex);
  const int64_t version = weight.is_inference() ? -1 : static_cast<int64_t>(weight._version());
  const std::array<int64_t, 4> input{x.size(0), x.size(1), x.size(2), x.size(3)};
  const bool rebuild = !s.weight_source.defined() || !s.weight_source.is_same(weight) ||
                       s.weight_version != version || s.input != input || s.stride != stride ||
                       s.padding != padding || s.activation != activation ||
                       s.has_bias != b.defined() || s.has_residual != residual.defined();
  if (rebuild) {
    dnnl::engine& engine = OnednnEngine();
    s.src_md = memory::desc(DimsOf(x), kF32, memory::format_tag::nhwc);
    s.dst_dims = {x.size(0), out_c, ho, wo};
    s.dst_md = memory::desc(s.dst_dims, kF32, memory::format_tag::nhwc);
    s.bias_md = b.defined() ? memory::desc({out_c}, kF32, memory::format_tag::a) : memory::desc();
    const memory::desc weights_any(DimsOf(weight), kF32, memory::format_tag::any);
    dnnl::post_ops ops;
    if (residual.defined()) ops.append_binary(dnnl::algorithm::binary_add, s.dst_md);
    switch (activation) {
      case ConvActivation::kNone:
        break;
      case ConvActivation::kRelu:
        ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_relu, 0.0f, 0.0f);
        break;
      case ConvActivation::kElu:
        ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_elu, 1.0f, 0.0f);
        break;
      case ConvActivation::kReluPlusEpsilon:
        ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_relu, 0.0f, 0.0f);
        ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_linear, 1.0f, 1e-8f);
        break;
    }
    dnnl::primitive_attr attr;
    attr.set_post_ops(ops);
    const Dims strides{stride, stride}, pads{padding, padding};
    const dnnl::convolution_forward::desc desc =
        b.defined() ? dnnl::convolution_forward::desc(
                          dnnl::prop_kind::forward_inference, dnnl::algorithm::convolution_direct,
                          s.src_md, weights_any, s.bias_md, s.dst_md, strides, pads, pads)
                    : dnnl::convolution_forward::desc(dnnl::prop_kind::forward_inference,
                                                      dnnl::algorithm::convolution_direct, s.src_md,
                                                      weights_any, s.dst_md, strides, pads, pads);
    const dnnl::convolution_forward::primitive_desc pd(desc, attr, engine);
    // The weights in oneDNN's own layout, once.
    const torch::Tensor w = weight.contiguous();
    memory user(memory::desc(DimsOf(weight), kF32, memory::format_tag::oihw), engine,
                w.data_ptr<float>());
    s.packed_weights = memory(pd.weights_desc(), engine);
    dnnl::stream stream(engine);
    dnnl::reorder(user, s.packed_weights).execute(stream, user, s.packed_weights);
    stream.wait();
    s.primitive = dnnl::convolution_forward(pd);
    s.weight_source = weight;
    s.weight_version = version;
    s.input = input;
    s.stride = stride;
    s.padding = padding;
    s.activation = activation;
    s.has_bias = b.defined();
    s.has_residual = residual.defined();
  }

  torch::Tensor out = torch::empty(s.dst_dims, x.options().memory_format(kNhwc));
  dnnl::engine& engine = OnednnEngine();
  std::unordered_map<int, memory> args{
      {DNNL_ARG_SRC, memory(s.src_md, engine, x.data_ptr<float>())},
      {DNNL_ARG_WEIGHTS, s.packed_weights},
      {DNNL_ARG_DST, memory(s.dst_md, engine, out.data_ptr<float>())}};
  if (b.defined()) args.emplace(DNNL_ARG_BIAS, memory(s.bias_md, engine, b.data_ptr<float>()));
  if (residual.defined()) {
    args.emplace(DNNL_ARG_ATTR_MULTIPLE_POST_OP(0) | DNNL_ARG_SRC_1,
                 memory(s.dst_md, engine, residual.data_ptr<float>()));
  }
  dnnl::stream stream(engine);
  s.primitive.execute(stream, args);
  stream.wait();
  if (record.isActive() && record.needsOutputs()) record.setOutputs(std::vector<c10::IValue>{out});
  return out;
}

}  // namespace devo::net
