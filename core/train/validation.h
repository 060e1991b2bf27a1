// The fixed validation objective of early stopping (TrainValidationOptions): the paper's loss
// on evenly spaced triplets of the target data, without augmentation, with planes fixed once,
// the networks in inference mode (BatchNorm running statistics, no gradient), so two
// evaluations of the same weights give the same number and a lower one means a better fit.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "core/config/train_config.h"
#include "core/net/devnet.h"
#include "core/train/batch_loader.h"
#include "core/train/triplet_dataset.h"

namespace devo::train {

class ValidationSet {
 public:
  /// min(options.samples, dataset.size()) triplets at evenly spaced indices of `dataset`, at
  /// height x width, in batches of `batch_size`.
  ValidationSet(const TripletDataset& dataset, const TrainValidationOptions& options, int height,
                int width, int batch_size, const net::DevNetConfig& net_config, uint64_t seed);

  size_t samples() const { return samples_; }
  /// The sample-weighted mean objective over the set. Leaves `model` in the mode it found it.
  double Loss(net::DevNet& model, const TrainLossOptions& loss) const;

 private:
  std::vector<Batch> batches_;
  std::vector<net::Planes> planes_;
  size_t samples_ = 0;
};

}  // namespace devo::train
