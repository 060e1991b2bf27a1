// BatchNorm2d whose training statistics can span several processes (synchronised BatchNorm,
// as torch.nn.SyncBatchNorm): data-parallel training splits a global batch over processes, and
// with a CrossProcessSum set the per-channel mean and variance a training forward normalises
// with (and puts into the running statistics) are those of the whole global batch, so N
// processes of batch B/N compute what one process of batch B would. The statistics are sums
// over processes made differentiable (SumOverProcesses: its backward sums the gradients over
// the processes in turn), so autograd gives the exact gradient of the global loss through them.
// Without a CrossProcessSum, or in eval mode, it is torch::nn::BatchNorm2d: the same ATen
// batch_norm call, parameter names and all (state dicts and checkpoints are unchanged).
// Torch-facing: only core/net and core/train include this header.
#pragma once

#include <torch/torch.h>

namespace devo::net {

/// A collective sum: every process of the group calls SumInPlace with a tensor of the same
/// shape, in the same order, and each gets the element-wise sum of all of them.
class CrossProcessSum : public torch::CustomClassHolder {
 public:
  virtual void SumInPlace(torch::Tensor& tensor) = 0;
};

/// The sum of `x` over the processes of `sum`; its gradient is the sum over the processes of
/// the gradients of their copies (the derivative of a sum that every process holds).
torch::Tensor SumOverProcesses(const torch::Tensor& x,
                               const c10::intrusive_ptr<CrossProcessSum>& sum);

/// torch::nn::BatchNorm2d's parameters, buffers (same names, order and initialisation) and
/// arithmetic (eps 1e-5, momentum 0.1, affine, running statistics), plus the cross-process
/// statistics. (LibTorch does not export what a subclass of its BatchNorm2dImpl links to.)
class BatchNorm2dImpl : public torch::nn::Cloneable<BatchNorm2dImpl> {
 public:
  explicit BatchNorm2dImpl(int64_t features, double epsilon = 1e-5, double average_momentum = 0.1);
  void reset() override;
  void pretty_print(std::ostream& stream) const override;
  torch::Tensor forward(const torch::Tensor& x);
  /// Training statistics over the processes of `sum` from now on (nullptr: this process only).
  void set_cross_process_sum(c10::intrusive_ptr<CrossProcessSum> sum) { sum_ = std::move(sum); }

  int64_t num_features;
  double eps, momentum;
  torch::Tensor weight, bias, running_mean, running_var, num_batches_tracked;

 private:
  torch::Tensor SynchronisedForward(const torch::Tensor& x);
  c10::intrusive_ptr<CrossProcessSum> sum_;
};
TORCH_MODULE(BatchNorm2d);

/// Puts every BatchNorm2d under `root` in eval mode (normalising with, and keeping, its running
/// statistics) whatever the mode of the modules around it; returns how many there are.
int FreezeStatistics(torch::nn::Module& root);

/// Sets `sum` on every BatchNorm2d under `root`; returns how many there are.
int SetCrossProcessSum(torch::nn::Module& root, const c10::intrusive_ptr<CrossProcessSum>& sum);

}  // namespace devo::net
