// DevNet's inference-only ops (core/net/inference_ops.h) against the plain LibTorch ops they
// replace, batch 1, channels-last, on 2 threads (devo's default):
// - the volume rendering: RenderDepthInference (what devo runs) against RenderDepth (what
//   training runs, here without autograd), K = 24, the depth net's scale 0 at 640x192 and
//   1024x320;
// - the decoder's last level at 640x192: nearest upsampling of 16 channels at 320x96 with
//   reflection padding (UpsampleConcatReflectPad, no skip), and with the 64-channel skip one
//   level up (32 channels at 160x48 upsampled to 320x96); the reflection padding of the
//   16-channel 640x192 features before the density head (ReflectPad1);
// - the ResNet stem's 3x3 / 2 max pooling of 64 channels at 320x96 (MaxPool3x3Stride2, oneDNN,
//   against max_pool2d, which computes indices along).
#include <benchmark/benchmark.h>

#include <torch/torch.h>

#include "core/net/inference_ops.h"
#include "core/net/volume_renderer.h"

namespace {

struct Inputs {
  torch::Tensor sigma, depth, ray;
};

// Densities as a trained head gives them: mostly thin, one opaque surface per pixel.
Inputs MakeInputs(int64_t width, int64_t height, int64_t planes) {
  torch::manual_seed(7);
  Inputs in;
  const auto disparity = torch::linspace(1.0 / 0.1, 1.0 / 100.0, planes, torch::kFloat64);
  in.depth = (1.0 / disparity).view({1, planes}).to(torch::kFloat32);
  auto raw = torch::randn({1, planes, height, width}) * 0.05;
  const auto surface = torch::randint(0, planes, {1, 1, height, width});
  raw = raw + 3.0 * (torch::arange(planes).view({1, planes, 1, 1}) == surface).to(torch::kFloat32);
  in.sigma = (torch::relu(raw) + 1e-8).contiguous(torch::MemoryFormat::ChannelsLast);
  in.ray = devo::net::RayLengthFactors(0.58 * width, 1.92 * height, 0.5 * width, 0.5 * height,
                                       height, width);
  return in;
}

void BM_Render(benchmark::State& state) {
  torch::InferenceMode guard;
  torch::set_num_threads(2);
  const bool fused = state.range(0) != 0;
  const Inputs in = MakeInputs(state.range(1), state.range(2), 24);
  const devo::net::RenderOptions options;
  for (auto _ : state) {
    auto out = fused ? devo::net::RenderDepthInference(in.sigma, in.depth, in.ray, options)
                     : devo::net::RenderDepth(in.sigma, in.depth, in.ray, options);
    benchmark::DoNotOptimize(out.depth.data_ptr<float>());
  }
}
BENCHMARK(BM_Render)
    ->ArgNames({"fused", "w", "h"})
    ->Args({1, 640, 192})
    ->Args({0, 640, 192})
    ->Args({1, 1024, 320})
    ->Args({0, 1024, 320})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

// Decoder features at inference: [1, C, H, W] channels-last.
torch::Tensor Features(int64_t c, int64_t h, int64_t w) {
  return torch::randn({1, c, h, w}).contiguous(torch::MemoryFormat::ChannelsLast);
}

void BM_UpsampleConcatPad(benchmark::State& state) {
  torch::InferenceMode guard;
  torch::set_num_threads(2);
  const bool fused = state.range(0) != 0, skip = state.range(1) != 0;
  const torch::Tensor x = skip ? Features(32, 48, 160) : Features(16, 96, 320);
  const torch::Tensor s = skip ? Features(64, 96, 320) : torch::Tensor();
  for (auto _ : state) {
    torch::Tensor out;
    if (fused) {
      out = devo::net::UpsampleConcatReflectPad(x, s);
    } else {
      out = torch::upsample_nearest2d(x, {2 * x.size(2), 2 * x.size(3)});
      if (skip) out = torch::cat({out, s}, 1);
      out =
          torch::reflection_pad2d(out, {1, 1, 1, 1}).contiguous(torch::MemoryFormat::ChannelsLast);
    }
    benchmark::DoNotOptimize(out.data_ptr<float>());
  }
}
BENCHMARK(BM_UpsampleConcatPad)
    ->ArgNames({"fused", "skip"})
    ->Args({1, 0})
    ->Args({0, 0})
    ->Args({1, 1})
    ->Args({0, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

// One op of one input, devo's form (fused:1) or LibTorch's (fused:0).
using Op = torch::Tensor (*)(const torch::Tensor&);
void RunOp(benchmark::State& state, const torch::Tensor& x, Op fused, Op plain) {
  torch::InferenceMode guard;
  torch::set_num_threads(2);
  const Op op = state.range(0) != 0 ? fused : plain;
  for (auto _ : state) benchmark::DoNotOptimize(op(x).data_ptr<float>());
}

void BM_ReflectPad(benchmark::State& state) {
  RunOp(state, Features(16, 192, 640), devo::net::ReflectPad1, [](const torch::Tensor& x) {
    return torch::reflection_pad2d(x, {1, 1, 1, 1}).contiguous(torch::MemoryFormat::ChannelsLast);
  });
}

void BM_MaxPool(benchmark::State& state) {
  RunOp(state, Features(64, 96, 320), devo::net::MaxPool3x3Stride2,
        [](const torch::Tensor& x) { return torch::max_pool2d(x, 3, 2, 1); });
}

// Both with the same arguments: devo's form, then LibTorch's.
const bool kRegistered = [] {
  for (auto* b : {benchmark::RegisterBenchmark("BM_ReflectPad", BM_ReflectPad),
                  benchmark::RegisterBenchmark("BM_MaxPool", BM_MaxPool)}) {
    b->ArgNames({"fused"})
        ->Arg(1)
        ->Arg(0)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->MinTime(1.0);
  }
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
