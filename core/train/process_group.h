// The process group of a data-parallel `devo train`: LibTorch's c10d engine, the one PyTorch's
// DistributedDataParallel runs on (a TCPStore for the rendezvous, hosted by rank 0; Gloo
// collectives over TCP). Every collective is blocking and bounded by the timeout: a process of
// the group that died, hangs or never joined turns into a PeerError naming the rank, the
// address and the timeout, never a hang.
// Torch-facing: only core/train and its tests include this header.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/net/batch_norm.h"
#include "core/train/distributed_options.h"

namespace devo::train {

class ProcessGroup {
 public:
  /// Joins the group `options` describe (rank 0 hosts the store; the others connect to it,
  /// retrying until the timeout). Throws PeerError when the group does not form in time,
  /// ConfigError for an impossible rank or world size.
  explicit ProcessGroup(const DistributedOptions& options);
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  int rank() const { return options_.rank; }
  int size() const { return options_.world_size; }
  const DistributedOptions& options() const { return options_; }

  /// Element-wise sums over the group, in place (contiguous float or double tensors).
  void SumInPlace(torch::Tensor& tensor);
  /// The sum over the group of `tensor` (a copy; `tensor` is left as it is).
  torch::Tensor Sum(const torch::Tensor& tensor);
  /// Sums every tensor of `tensors` (of any shapes) over the group, packed into buckets of
  /// about 32 MB so that large models take few collectives and bounded extra memory.
  void SumInPlace(const std::vector<torch::Tensor>& tensors);
  /// Sums the gradients of `module`'s parameters over the group (those that have one: the
  /// same on every rank, as every rank runs the same graph).
  void SumGradients(torch::nn::Module& module);
  /// Replaces `tensor` on every rank by rank 0's.
  void Broadcast(torch::Tensor& tensor);
  /// Replaces `bytes` on every rank by rank 0's.
  void BroadcastBytes(std::string* bytes);
  /// The group as a CrossProcessSum for synchronised BatchNorm.
  c10::intrusive_ptr<net::CrossProcessSum> BatchNormSum();

  /// Whether a collective has failed (then every later one fails at once too).
  bool broken() const { return !failure_.empty(); }
  /// The PeerError message of the first failure ("" while none).
  const std::string& failure() const { return failure_; }

 private:
  struct Impl;
  void Wait(const char* what, const std::function<void()>& run);
  DistributedOptions options_;
  std::unique_ptr<Impl> impl_;
  std::string failure_;
};

}  // namespace devo::train
