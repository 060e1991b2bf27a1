// Training speed: samples per second of one full DevNet training step (depth on the target
// with all four scales, source depths for M_o and L_d without gradient, pose on both pairs,
// every loss term, backward, Adam) at 192x640, batch 4, ResNet-18, K = 24, on 2 threads.
// tools/bench_train_pytorch.py runs the same model and losses in PyTorch eager for the ratio
// (bench/run_train_bench.sh runs both).
//
//   train_bench [--threads N] [--steps N] [--height H] [--width W] [--batch B]
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/net/devnet.h"
#include "core/train/objective.h"

int main(int argc, char** argv) {
  int threads = 2, steps = 5, height = 192, width = 640, batch = 4;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const int v = std::atoi(argv[i + 1]);
    if (a == "--threads") threads = v;
    if (a == "--steps") steps = v;
    if (a == "--height") height = v;
    if (a == "--width") width = v;
    if (a == "--batch") batch = v;
  }
  torch::set_num_threads(threads);
  torch::manual_seed(1);
  devo::net::DevNetConfig c;
  c.height = height;
  c.width = width;
  c.planes = 24;
  c.softplus_density = true;
  devo::net::DevNet model(c);
  model->train();
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(1e-4));
  devo::train::Batch b;
  b.colour = torch::rand({batch, 3, 3, height, width});
  b.colour_aug = b.colour.clone();
  b.k = torch::tensor({0.58 * width, 0.0, 0.5 * width - 0.5, 0.0, 1.92 * height, 0.5 * height - 0.5,
                       0.0, 0.0, 1.0},
                      torch::kFloat32)
            .view({1, 3, 3})
            .repeat({batch, 1, 1});
  devo::TrainLossOptions o;
  std::vector<double> ms;
  for (int s = 0; s < steps + 1; ++s) {
    const auto t0 = std::chrono::steady_clock::now();
    auto gen = at::detail::createCPUGenerator(s);
    const auto planes = devo::net::MakePlanes(batch, c.plane_options(), true, gen);
    auto terms = devo::train::ComputeLoss(model, b, planes, o);
    adam.zero_grad();
    terms.total.backward();
    adam.step();
    const double t =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (s > 0) ms.push_back(t);  // the first step warms up allocator and oneDNN caches
  }
  std::sort(ms.begin(), ms.end());
  const double median = ms[ms.size() / 2];
  std::printf(
      "{\"impl\": \"devo (LibTorch C++)\", \"height\": %d, \"width\": %d, \"batch\": %d, "
      "\"threads\": %d, \"step_ms\": %.1f, \"samples_per_s\": %.3f}\n",
      height, width, batch, threads, median, batch * 1000.0 / median);
  return 0;
}
