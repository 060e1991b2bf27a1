#include "core/net/batch_norm.h"

namespace devo::net {
namespace {

struct SumOverProcessesFunction : torch::autograd::Function<SumOverProcessesFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                               const c10::intrusive_ptr<CrossProcessSum>& sum) {
    ctx->saved_data["sum"] = c10::IValue::make_capsule(sum);
    torch::Tensor out = x.clone();
    sum->SumInPlace(out);
    return out;
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    auto sum =
        c10::static_intrusive_pointer_cast<CrossProcessSum>(ctx->saved_data["sum"].toCapsule());
    torch::Tensor g = grads[0].contiguous().clone();
    sum->SumInPlace(g);
    return {g, torch::Tensor()};
  }
};

}  // namespace

torch::Tensor SumOverProcesses(const torch::Tensor& x,
                               const c10::intrusive_ptr<CrossProcessSum>& sum) {
  return SumOverProcessesFunction::apply(x, sum);
}

BatchNorm2dImpl::BatchNorm2dImpl(int64_t features, double epsilon, double average_momentum)
    : num_features(features), eps(epsilon), momentum(average_momentum) {
  reset();  // NOLINT(clang-analyzer-optin.cplusplus.VirtualCall): as torch's modules do
}

void BatchNorm2dImpl::reset() {
  // torch::nn::BatchNorm2d's registration order and initial values.
  weight = register_parameter("weight", torch::ones({num_features}));
  bias = register_parameter("bias", torch::zeros({num_features}));
  running_mean = register_buffer("running_mean", torch::zeros({num_features}));
  running_var = register_buffer("running_var", torch::ones({num_features}));
  num_batches_tracked = register_buffer("num_batches_tracked", torch::tensor(0, torch::kLong));
}

void BatchNorm2dImpl::pretty_print(std::ostream& stream) const {
  stream << "devo::net::BatchNorm2d(" << num_features << ", eps=" << eps
         << ", momentum=" << momentum << (sum_ ? ", synchronised" : "") << ")";
}

torch::Tensor BatchNorm2dImpl::forward(const torch::Tensor& x) {
  TORCH_CHECK(x.dim() == 4, "BatchNorm2d expects [N, C, H, W], got ", x.sizes());
  if (sum_ && is_training()) return SynchronisedForward(x);
  if (is_training()) num_batches_tracked += 1;
  // What torch::nn::BatchNorm2d's forward calls.
  return torch::nn::functional::detail::batch_norm(x, running_mean, running_var, weight, bias,
                                                   is_training(), momentum, eps);
}

torch::Tensor BatchNorm2dImpl::SynchronisedForward(const torch::Tensor& x) {
  const int64_t c = x.size(1);
  const std::vector<int64_t> channels{1, c, 1, 1};
  // Two passes (mean, then the centred second moment), as accurate as one process's BatchNorm.
  const torch::Tensor local_count =
      torch::full({1}, static_cast<double>(x.numel()) / static_cast<double>(c),
                  x.options().requires_grad(false));
  const torch::Tensor first = SumOverProcesses(torch::cat({x.sum({0, 2, 3}), local_count}), sum_);
  const torch::Tensor n = first.narrow(0, c, 1).detach();
  const torch::Tensor mean = first.narrow(0, 0, c) / n;
  const torch::Tensor centred = x - mean.view(channels);
  const torch::Tensor var = SumOverProcesses((centred * centred).sum({0, 2, 3}), sum_) / n;
  const torch::Tensor inv_std = torch::rsqrt(var + eps);
  torch::Tensor y = centred * (inv_std * weight).view(channels) + bias.view(channels);
  torch::NoGradGuard no_grad;
  num_batches_tracked += 1;
  const double count = n.item<double>();
  running_mean.mul_(1 - momentum).add_(mean.detach(), momentum);
  // The running variance is the unbiased one, as torch's BatchNorm keeps it.
  running_var.mul_(1 - momentum).add_(var.detach() * (count / std::max(count - 1, 1.0)), momentum);
  return y;
}

int FreezeStatistics(torch::nn::Module& root) {
  int n = 0;
  for (const auto& m : root.modules(/*include_self=*/true)) {
    if (auto* bn = dynamic_cast<BatchNorm2dImpl*>(m.get())) {
      bn->eval();
      ++n;
    }
  }
  return n;
}

int SetCrossProcessSum(torch::nn::Module& root, const c10::intrusive_ptr<CrossProcessSum>& sum) {
  int n = 0;
  for (const auto& m : root.modules(/*include_self=*/true)) {
    if (auto* bn = dynamic_cast<BatchNorm2dImpl*>(m.get())) {
      bn->set_cross_process_sum(sum);
      ++n;
    }
  }
  return n;
}

}  // namespace devo::net
