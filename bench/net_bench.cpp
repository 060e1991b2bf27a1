// DevNet CPU inference speed: milliseconds per frame for depth (encoder, density decoder,
// rendering at scale 0) and pose, at 192x640 and 320x1024, ResNet-18 and -50, K = 24, on the
// thread count asked for (default 2); the FLOPs of each network (convolutions, counted from
// the shapes LibTorch reports) and the achieved GFLOP/s, beside the GFLOP/s of one plain large
// 3x3 convolution on this machine (the practical limit: the fastest of LibTorch's NCHW and
// channels-last convolutions and devo's packed oneDNN one). tools/bench_devnet_pytorch.py runs
// the same architecture in PyTorch eager for the side-by-side ratio.
//
//   net_bench [--threads N] [--repeat N] [--json FILE] [--channels-last 0|1] [--fold-bn 0|1]
//             [--profile N]
// (--fold-bn 1, the default: BatchNorm folded into the convolutions, as devo's inference runs;
// --profile N: after the timings, each network's N most expensive operators by self time per
// frame, with their output shapes, from ATen's RecordFunction hooks on the calling thread.)
#include <ATen/record_function.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/net/devnet.h"
#include "core/net/packed_conv.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Timing {
  double median_ms = 0, best_ms = 0;
};

// Median and best of `repeat` runs after 2 warm-ups (allocator, oneDNN primitive caches). On a
// shared machine other load only ever adds time, so the best run is the steadier figure.
Timing TimeMs(const std::function<void()>& fn, int repeat) {
  for (int i = 0; i < 2; ++i) fn();
  std::vector<double> ms;
  for (int i = 0; i < repeat; ++i) {
    const auto t0 = Clock::now();
    fn();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return {ms[ms.size() / 2], ms.front()};
}

// Convolution FLOPs (2 x multiply-adds) of one call of `fn`, from the shapes of aten::conv2d and
// of devo's packed inference convolutions (devo::packed_conv, core/net/packed_conv.h).
double CountConvFlops(const std::function<void()>& fn) {
  static thread_local double flops = 0.0;
  flops = 0.0;
  auto handle = at::addThreadLocalCallback(
      at::RecordFunctionCallback(
          nullptr,
          [](const at::RecordFunction& f, at::ObserverContext*) {
            if (std::strcmp(f.name(), "aten::conv2d") != 0 &&
                std::strcmp(f.name(), "devo::packed_conv") != 0)
              return;
            const auto& inputs = f.inputs();
            const auto& outputs = f.outputs();
            if (inputs.size() < 2 || outputs.empty() || !outputs[0].isTensor()) return;
            const at::Tensor w = inputs[1].toTensor();
            flops += 2.0 * static_cast<double>(outputs[0].toTensor().numel()) *
                     static_cast<double>(w.numel()) / static_cast<double>(w.size(0));
          })
          .needsInputs(true)
          .needsOutputs(true)
          .scopes({at::RecordScope::FUNCTION}));
  fn();
  at::removeCallback(handle);
  return flops;
}

// Self time of every ATen operator that `fn` calls on this thread (intra-op worker threads
// are inside their operator's time), summed by operator name and output shape over `runs`
// calls; prints the `top` largest in ms per call.
void ProfileOps(const std::function<void()>& fn, int runs, int top) {
  struct Frame {
    Clock::time_point start;
    double children_ms = 0;
  };
  struct Context : at::ObserverContext {
    size_t depth = 0;
  };
  static thread_local std::vector<Frame> stack;
  static thread_local std::map<std::string, std::pair<double, int>> self_ms;
  stack.clear();
  self_ms.clear();
  auto handle = at::addThreadLocalCallback(
      at::RecordFunctionCallback(
          [](const at::RecordFunction&) -> std::unique_ptr<at::ObserverContext> {
            stack.push_back({Clock::now(), 0.0});
            auto c = std::make_unique<Context>();
            c->depth = stack.size();
            return c;
          },
          [](const at::RecordFunction& f, at::ObserverContext* ctx) {
            if (ctx == nullptr || stack.size() != static_cast<Context*>(ctx)->depth) return;
            const Frame frame = stack.back();
            stack.pop_back();
            const double ms =
                std::chrono::duration<double, std::milli>(Clock::now() - frame.start).count();
            if (!stack.empty()) stack.back().children_ms += ms;
            std::string key = f.name();
            const auto& outputs = f.outputs();
            if (!outputs.empty() && outputs[0].isTensor()) {
              key += " ->";
              for (const int64_t d : outputs[0].toTensor().sizes()) key += " " + std::to_string(d);
            }
            auto& entry = self_ms[key];
            entry.first += ms - frame.children_ms;
            ++entry.second;
          })
          .needsOutputs(true)
          .scopes({at::RecordScope::FUNCTION}));
  for (int i = 0; i < runs; ++i) fn();
  at::removeCallback(handle);
  std::vector<std::pair<double, std::string>> rows;
  double total = 0;
  for (const auto& [key, v] : self_ms) {
    rows.emplace_back(v.first / runs, key + " (x" + std::to_string(v.second / runs) + ")");
    total += v.first / runs;
  }
  std::sort(rows.rbegin(), rows.rend());
  std::printf("    operators' self time: %.1f ms a call in all\n", total);
  for (size_t i = 0; i < rows.size() && i < static_cast<size_t>(top); ++i) {
    std::printf("    %8.2f ms  %s\n", rows[i].first, rows[i].second.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 2, repeat = 10, profile = 0;
  bool channels_last = false, fold_bn = true;
  std::string json_path;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--repeat")) repeat = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--json")) json_path = argv[i + 1];
    if (!std::strcmp(argv[i], "--channels-last")) channels_last = std::atoi(argv[i + 1]) != 0;
    if (!std::strcmp(argv[i], "--fold-bn")) fold_bn = std::atoi(argv[i + 1]) != 0;
    if (!std::strcmp(argv[i], "--profile")) profile = std::atoi(argv[i + 1]);
  }
  torch::set_num_threads(threads);
  torch::InferenceMode guard;
  std::string json = "{\n  \"threads\": " + std::to_string(threads) + ",\n  \"runs\": [\n";

  // The practical limit: one large 3x3 convolution, 256 -> 256 channels at 48 x 160, in three
  // forms (LibTorch NCHW, LibTorch channels-last, devo's packed oneDNN convolution), each timed
  // before and after the networks; the limit is the fastest form's better time.
  torch::nn::Conv2d conv(torch::nn::Conv2dOptions(256, 256, 3).padding(1));
  const torch::Tensor conv_x = torch::randn({1, 256, 48, 160});
  const torch::Tensor conv_x_cl = conv_x.contiguous(torch::MemoryFormat::ChannelsLast);
  const torch::Tensor conv_w_cl = conv->weight.contiguous(torch::MemoryFormat::ChannelsLast);
  devo::net::PackedConv packed_conv;
  struct ConvForm {
    const char* name;
    std::function<void()> run;
    Timing t;
  };
  std::vector<ConvForm> forms = {
      {"torch-nchw", [&] { conv(conv_x); }, {}},
      {"torch-nhwc", [&] { torch::conv2d(conv_x_cl, conv_w_cl, conv->bias, 1, 1); }, {}},
      {"packed-nhwc",
       [&] {
         packed_conv.Run(conv_x_cl, conv->weight, conv->bias, 1, 1,
                         devo::net::ConvActivation::kNone);
       },
       {}}};
  const double conv_gflop = CountConvFlops(forms[0].run) / 1e9;
  for (auto& f : forms) {
    f.t = TimeMs(f.run, repeat);
    std::printf(
        "plain 3x3 conv 256->256 @48x160, %-11s: %.2f ms (best %.2f), %.2f GFLOP, %.1f GFLOP/s\n",
        f.name, f.t.median_ms, f.t.best_ms, conv_gflop, conv_gflop / f.t.best_ms * 1e3);
  }
  std::printf("%-6s %-9s %-6s %10s %8s %8s %9s %10s\n", "resnet", "size", "net", "ms/frame", "best",
              "GFLOP", "GFLOP/s", "params(M)");
  bool first = true;
  for (const int layers : {18, 50}) {
    for (const auto& [h, w] : std::vector<std::pair<int, int>>{{192, 640}, {320, 1024}}) {
      devo::net::DevNetConfig c;
      c.depth_layers = layers;
      c.pose_layers = 18;
      c.planes = 24;
      c.height = h;
      c.width = w;
      torch::manual_seed(0);
      devo::net::DevNet model(c);
      model->eval();
      if (fold_bn) model->FoldBatchNorm();
      torch::Tensor image = torch::rand({1, 3, h, w});
      torch::Tensor pair = torch::rand({1, 6, h, w});
      if (channels_last) {
        devo::net::ToChannelsLast(*model);
        image = image.contiguous(torch::MemoryFormat::ChannelsLast);
        pair = pair.contiguous(torch::MemoryFormat::ChannelsLast);
      }
      const devo::net::Planes planes = devo::net::MakePlanes(1, c.plane_options(), false);
      const double fx = 0.58 * w, fy = 1.92 * h, cx = 0.5 * w - 0.5, cy = 0.5 * h - 0.5;
      auto depth = [&] { model->PredictDepth(image, planes, fx, fy, cx, cy, false); };
      auto pose = [&] { model->PredictPose(pair); };
      const int64_t depth_params = devo::net::CountParameters(*model->depth_encoder) +
                                   devo::net::CountParameters(model->decoder_module());
      const int64_t pose_params = devo::net::CountParameters(*model->pose_encoder) +
                                  devo::net::CountParameters(*model->pose_decoder);
      for (const auto& [name, fn, params] :
           {std::make_tuple("depth", std::function<void()>(depth), depth_params),
            std::make_tuple("pose", std::function<void()>(pose), pose_params)}) {
        const Timing t = TimeMs(fn, repeat);
        const double ms = t.median_ms;
        const double gflop = CountConvFlops(fn) / 1e9;
        std::printf("R%-5d %4dx%-4d %-6s %10.1f %8.1f %8.2f %9.1f %10.2f\n", layers, w, h, name, ms,
                    t.best_ms, gflop, gflop / t.best_ms * 1e3, params / 1e6);
        if (profile > 0) ProfileOps(fn, repeat, profile);
        json += std::string(first ? "" : ",\n") + "    {\"net\": \"" + name +
                "\", \"resnet\": " + std::to_string(layers) + ", \"height\": " + std::to_string(h) +
                ", \"width\": " + std::to_string(w) + ", \"ms\": " + std::to_string(ms) +
                ", \"best_ms\": " + std::to_string(t.best_ms) +
                ", \"gflop\": " + std::to_string(gflop) +
                ", \"params\": " + std::to_string(params) + "}";
        first = false;
      }
    }
  }
  const ConvForm* fastest = nullptr;
  for (auto& f : forms) {
    const Timing again = TimeMs(f.run, repeat);
    std::printf("plain 3x3 conv again, %-11s: best %.2f ms\n", f.name, again.best_ms);
    if (again.best_ms < f.t.best_ms) f.t.best_ms = again.best_ms;
    if (again.median_ms < f.t.median_ms) f.t.median_ms = again.median_ms;
    if (fastest == nullptr || f.t.best_ms < fastest->t.best_ms) fastest = &f;
  }
  std::printf("limit %.1f GFLOP/s (%s)\n", conv_gflop / fastest->t.best_ms * 1e3, fastest->name);
  json += ",\n    {\"net\": \"conv3x3\", \"form\": \"" + std::string(fastest->name) +
          "\", \"ms\": " + std::to_string(fastest->t.median_ms) +
          ", \"best_ms\": " + std::to_string(fastest->t.best_ms) +
          ", \"gflop\": " + std::to_string(conv_gflop) + "}";
  json += "\n  ]\n}\n";
  if (!json_path.empty()) std::ofstream(json_path) << json;
  return 0;
}
