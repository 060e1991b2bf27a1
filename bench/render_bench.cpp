// DevNet's volume rendering at inference: the fused one-pass renderer (RenderDepthInference,
// what devo runs) against the plain differentiable renderer (RenderDepth, what training runs,
// here also without autograd), K = 24 planes, channels-last densities from a ReLU head, batch 1,
// on 2 threads (devo's default). Sizes: the depth net's scale 0 at 640x192 and 1024x320.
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

void Run(benchmark::State& state, bool fused) {
  torch::InferenceMode guard;
  torch::set_num_threads(2);
  const Inputs in = MakeInputs(state.range(0), state.range(1), 24);
  const devo::net::RenderOptions options;
  for (auto _ : state) {
    auto out = fused ? devo::net::RenderDepthInference(in.sigma, in.depth, in.ray, options)
                     : devo::net::RenderDepth(in.sigma, in.depth, in.ray, options);
    benchmark::DoNotOptimize(out.depth.data_ptr<float>());
  }
}

void BM_RenderFused(benchmark::State& state) { Run(state, true); }
void BM_RenderPlain(benchmark::State& state) { Run(state, false); }

BENCHMARK(BM_RenderFused)
    ->ArgNames({"w", "h"})
    ->Args({640, 192})
    ->Args({1024, 320})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK(BM_RenderPlain)
    ->ArgNames({"w", "h"})
    ->Args({640, 192})
    ->Args({1024, 320})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
