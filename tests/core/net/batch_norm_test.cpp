// Synchronised BatchNorm (core/net/batch_norm.h) against torch's own BatchNorm2d on the whole
// batch: two "processes" (threads, each with half the batch) whose statistics are summed by a
// rendezvous must give torch's outputs, input gradients, summed parameter gradients and running
// statistics.
#include "core/net/batch_norm.h"

#include <gtest/gtest.h>

#include <array>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace devo::net {
namespace {

// Two threads meet here; each gets the sum of both tensors.
class TwoThreadSum {
 public:
  void Sum(int slot, torch::Tensor& t) {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return !full_; });  // the previous round has been taken
    in_[static_cast<size_t>(slot)] = t.clone();
    if (++arrived_ == 2) {
      result_ = in_[0] + in_[1];
      full_ = true;
      cv_.notify_all();
    } else {
      cv_.wait(lock, [&] { return full_; });
    }
    t.copy_(result_);
    ++calls_;
    if (++taken_ == 2) {
      taken_ = arrived_ = 0;
      full_ = false;
      cv_.notify_all();
    }
  }
  int calls() const { return calls_; }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::array<torch::Tensor, 2> in_;
  torch::Tensor result_;
  int arrived_ = 0, taken_ = 0, calls_ = 0;
  bool full_ = false;
};

class Slot : public CrossProcessSum {
 public:
  Slot(TwoThreadSum* sum, int slot) : sum_(sum), slot_(slot) {}
  void SumInPlace(torch::Tensor& t) override { sum_->Sum(slot_, t); }

 private:
  TwoThreadSum* sum_;
  int slot_;
};

double MaxDiff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>();
}

TEST(SyncBatchNorm, TwoHalvesGiveTheWholeBatchsForwardBackwardAndRunningStatistics) {
  torch::manual_seed(3);
  const int64_t n = 4, c = 3, h = 5, w = 6;
  const torch::Tensor x = torch::randn({n, c, h, w}, torch::kFloat64) * 2 + 0.7;
  const torch::Tensor upstream = torch::randn({n, c, h, w}, torch::kFloat64);
  torch::nn::BatchNorm2d reference(c);
  reference->to(torch::kFloat64);
  {
    torch::NoGradGuard no_grad;
    reference->weight.copy_(torch::randn({c}));
    reference->bias.copy_(torch::randn({c}));
  }
  // A nonlinear loss of the output, so the backward sees a varied upstream gradient.
  auto loss_of = [&](const torch::Tensor& y, const torch::Tensor& g) { return (y * y * g).sum(); };
  const torch::Tensor xr = x.clone().requires_grad_(true);
  const torch::Tensor yr = reference->forward(xr);
  loss_of(yr, upstream).backward();

  TwoThreadSum meeting;
  std::array<BatchNorm2d, 2> halves{BatchNorm2d(c), BatchNorm2d(c)};
  std::array<torch::Tensor, 2> xs, ys;
  for (int r = 0; r < 2; ++r) {
    BatchNorm2d& bn = halves[static_cast<size_t>(r)];
    bn->to(torch::kFloat64);
    torch::NoGradGuard no_grad;
    bn->weight.copy_(reference->weight);
    bn->bias.copy_(reference->bias);
  }
  ASSERT_EQ(SetCrossProcessSum(*halves[0], c10::make_intrusive<Slot>(&meeting, 0)), 1);
  ASSERT_EQ(SetCrossProcessSum(*halves[1], c10::make_intrusive<Slot>(&meeting, 1)), 1);
  std::vector<std::thread> threads;
  threads.reserve(2);
  for (int r = 0; r < 2; ++r) {
    threads.emplace_back([&, r] {
      const auto i = static_cast<size_t>(r);
      xs[i] = x.narrow(0, r * n / 2, n / 2).clone().requires_grad_(true);
      ys[i] = halves[i]->forward(xs[i]);
      loss_of(ys[i], upstream.narrow(0, r * n / 2, n / 2)).backward();
    });
  }
  for (auto& t : threads) t.join();
  // Forward: 2 sums (mean, variance); backward: the 2 again, for each thread.
  EXPECT_EQ(meeting.calls(), 8);
  for (int r = 0; r < 2; ++r) {
    const auto i = static_cast<size_t>(r);
    EXPECT_LT(MaxDiff(ys[i], yr.narrow(0, r * n / 2, n / 2)), 1e-12) << "rank " << r;
    EXPECT_LT(MaxDiff(xs[i].grad(), xr.grad().narrow(0, r * n / 2, n / 2)), 1e-12) << r;
    EXPECT_LT(MaxDiff(halves[i]->running_mean, reference->running_mean), 1e-12) << r;
    EXPECT_LT(MaxDiff(halves[i]->running_var, reference->running_var), 1e-12) << r;
    EXPECT_EQ(halves[i]->num_batches_tracked.item<int64_t>(), 1);
  }
  // Each rank's parameter gradients are its share: their sum is the whole batch's.
  EXPECT_LT(MaxDiff(halves[0]->weight.grad() + halves[1]->weight.grad(), reference->weight.grad()),
            1e-12);
  EXPECT_LT(MaxDiff(halves[0]->bias.grad() + halves[1]->bias.grad(), reference->bias.grad()),
            1e-12);
  // A half alone (no sum) normalises with its own statistics: different from the whole's.
  BatchNorm2d alone(c);
  alone->to(torch::kFloat64);
  {
    torch::NoGradGuard no_grad;
    alone->weight.copy_(reference->weight);
    alone->bias.copy_(reference->bias);
  }
  EXPECT_GT(MaxDiff(alone->forward(x.narrow(0, 0, n / 2)), yr.narrow(0, 0, n / 2)), 1e-3);
}

TEST(SyncBatchNorm, WithoutASumOrInEvalModeItIsTorchsBatchNorm) {
  torch::manual_seed(4);
  const torch::Tensor x = torch::randn({2, 4, 3, 3});
  torch::nn::BatchNorm2d reference(4);
  BatchNorm2d ours(4);
  EXPECT_TRUE(torch::equal(ours->forward(x), reference->forward(x)));
  EXPECT_TRUE(torch::equal(ours->running_var, reference->running_var));
  // The parameter and buffer names a checkpoint holds are torch's.
  std::vector<std::string> names, reference_names;
  for (const auto& p : ours->named_parameters()) names.push_back(p.key());
  for (const auto& p : ours->named_buffers()) names.push_back(p.key());
  for (const auto& p : reference->named_parameters()) reference_names.push_back(p.key());
  for (const auto& p : reference->named_buffers()) reference_names.push_back(p.key());
  EXPECT_EQ(names, reference_names);
  // Eval mode never calls the sum (a group of one process would deadlock otherwise).
  TwoThreadSum meeting;
  SetCrossProcessSum(*ours, c10::make_intrusive<Slot>(&meeting, 0));
  ours->eval();
  reference->eval();
  EXPECT_TRUE(torch::equal(ours->forward(x), reference->forward(x)));
  EXPECT_EQ(meeting.calls(), 0);
}

}  // namespace
}  // namespace devo::net
