// Training speed: samples per second of one full DevNet training step (depth on the target
// with all four scales, source depths for M_o and L_d without gradient, pose on both pairs,
// every loss term, backward, Adam) at 192x640, batch 4, ResNet-18, K = 24, on 2 threads.
// tools/bench_train_pytorch.py runs the same model and losses in PyTorch eager for the ratio
// (bench/run_train_bench.sh runs both).
// Data-parallel: with --world-size W, W processes (started with --rank 0..W-1 and the same
// --master-port) each run their shard of the global batch B as `devo train` does
// (synchronised BatchNorm, L_d's normaliser and the gradients summed over the ranks over
// 127.0.0.1); rank 0 prints the global samples per second and the gradient sum's time.
//
//   train_bench [--threads N] [--steps N] [--height H] [--width W] [--batch B] [--planes K]
//               [--world-size W --rank R --master-port P]
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/net/batch_norm.h"
#include "core/net/devnet.h"
#include "core/train/objective.h"
#include "core/train/process_group.h"

int main(int argc, char** argv) {
  int threads = 2, steps = 5, height = 192, width = 640, batch = 4, planes = 24;
  devo::train::DistributedOptions dist;
  dist.timeout_s = 600;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const int v = std::atoi(argv[i + 1]);
    if (a == "--threads") threads = v;
    if (a == "--steps") steps = v;
    if (a == "--height") height = v;
    if (a == "--width") width = v;
    if (a == "--batch") batch = v;
    if (a == "--planes") planes = v;
    if (a == "--world-size") dist.world_size = v;
    if (a == "--rank") dist.rank = v;
    if (a == "--master-port") dist.master_port = v;
  }
  std::unique_ptr<devo::train::ProcessGroup> group;
  if (dist.enabled()) group = std::make_unique<devo::train::ProcessGroup>(dist);
  const int world = dist.world_size;
  const int shard_size = batch / world;
  torch::set_num_threads(threads);
  torch::manual_seed(1);
  devo::net::DevNetConfig c;
  c.height = height;
  c.width = width;
  c.planes = planes;
  c.softplus_density = true;
  devo::net::DevNet model(c);
  devo::train::BatchShard shard;
  if (group) {
    devo::net::SetCrossProcessSum(*model, group->BatchNormSum());
    shard.fraction = 1.0 / world;
    shard.sum_over_ranks = [&](const torch::Tensor& t) { return group->Sum(t); };
  }
  model->train();
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(1e-4));
  devo::train::Batch b;
  b.colour = torch::rand({shard_size, 3, 3, height, width});
  b.colour_aug = b.colour.clone();
  b.k = torch::tensor({0.58 * width, 0.0, 0.5 * width - 0.5, 0.0, 1.92 * height, 0.5 * height - 0.5,
                       0.0, 0.0, 1.0},
                      torch::kFloat32)
            .view({1, 3, 3})
            .repeat({shard_size, 1, 1});
  devo::TrainLossOptions o;
  std::vector<double> ms, sum_ms;
  for (int s = 0; s < steps + 1; ++s) {
    const auto t0 = std::chrono::steady_clock::now();
    auto gen = at::detail::createCPUGenerator(s);
    auto sampled = devo::net::MakePlanes(batch, c.plane_options(), true, gen);
    sampled.depth =
        sampled.depth.narrow(0, static_cast<int64_t>(dist.rank) * shard_size, shard_size)
            .contiguous();
    sampled.disparity =
        sampled.disparity.narrow(0, static_cast<int64_t>(dist.rank) * shard_size, shard_size)
            .contiguous();
    auto terms = devo::train::ComputeLoss(model, b, sampled, o, group ? &shard : nullptr);
    adam.zero_grad();
    (group ? terms.total * shard.fraction : terms.total).backward();
    double sum_t = 0;
    if (group) {
      const auto t1 = std::chrono::steady_clock::now();
      group->SumGradients(*model);
      sum_t =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
    }
    adam.step();
    const double t =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (s > 0) {  // the first step warms up allocator and oneDNN caches
      ms.push_back(t);
      sum_ms.push_back(sum_t);
    }
  }
  std::sort(ms.begin(), ms.end());
  std::sort(sum_ms.begin(), sum_ms.end());
  const double median = ms[ms.size() / 2];
  int64_t parameters = 0;
  for (const auto& p : model->parameters()) parameters += p.numel();
  if (dist.rank == 0) {
    std::printf(
        "{\"impl\": \"devo (LibTorch C++)\", \"height\": %d, \"width\": %d, \"batch\": %d, "
        "\"planes\": %d, \"ranks\": %d, \"threads\": %d, \"step_ms\": %.1f, \"gradient_sum_ms\": "
        "%.1f, "
        "\"gradient_mb\": %.1f, \"samples_per_s\": %.3f}\n",
        height, width, batch, planes, world, threads, median, sum_ms[sum_ms.size() / 2],
        static_cast<double>(parameters) * 4 / 1e6, batch * 1000.0 / median);
  }
  return 0;
}
