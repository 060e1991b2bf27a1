#include "core/train/validation.h"

#include <algorithm>

#include "core/train/objective.h"

namespace devo::train {

ValidationSet::ValidationSet(const TripletDataset& dataset, const TrainValidationOptions& options,
                             int height, int width, int batch_size,
                             const net::DevNetConfig& net_config, uint64_t seed) {
  const size_t n = std::min(static_cast<size_t>(options.samples), dataset.size());
  std::vector<size_t> indices;
  for (size_t i = 0; i < n; ++i) indices.push_back(i * dataset.size() / n);
  TrainAugmentOptions none;
  none.flip = false;
  none.colour_jitter = false;
  auto gen = at::detail::createCPUGenerator(seed);
  for (size_t first = 0; first < n; first += static_cast<size_t>(batch_size)) {
    const size_t last = std::min(n, first + static_cast<size_t>(batch_size));
    const std::vector<size_t> chunk(indices.begin() + static_cast<std::ptrdiff_t>(first),
                                    indices.begin() + static_cast<std::ptrdiff_t>(last));
    batches_.push_back(MakeBatch(dataset, chunk, height, width, none, seed, 0));
    planes_.push_back(TrainingPlanes(net_config, static_cast<int64_t>(chunk.size()), gen));
  }
  samples_ = n;
}

double ValidationSet::Loss(net::DevNet& model, const TrainLossOptions& loss) const {
  // Each module's mode, to restore as it was (frozen BatchNorms stay in eval mode); modules()
  // lists a parent before its children, so restoring in that order overrides what a parent's
  // train() set on them.
  const std::vector<std::shared_ptr<torch::nn::Module>> modules = model->modules();
  std::vector<bool> training;
  training.reserve(modules.size());
  for (const auto& m : modules) training.push_back(m->is_training());
  model->eval();
  torch::NoGradGuard no_grad;
  double sum = 0;
  for (size_t i = 0; i < batches_.size(); ++i) {
    const LossTerms terms = ComputeLoss(model, batches_[i], planes_[i], loss);
    sum += terms.total.item<double>() * static_cast<double>(batches_[i].ids.size());
  }
  for (size_t i = 0; i < modules.size(); ++i) modules[i]->train(training[i]);
  return sum / static_cast<double>(samples_);
}

}  // namespace devo::train
