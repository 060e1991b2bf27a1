// Batches for training: samples resized to the network resolution with intrinsics scaled to
// match, Monodepth2's augmentation (a colour jitter shared by the three frames of a sample,
// horizontal flip), loaded by worker threads ahead of the step that needs them.
//
// Every batch is a pure function of (seed, step): the epoch's order is a seeded permutation
// and each sample's augmentation draws from a generator seeded by (seed, epoch, sample), so a
// resumed training sees exactly the batches an uninterrupted one would.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <deque>
#include <future>
#include <string>
#include <vector>

#include "core/config/train_config.h"
#include "core/train/triplet_dataset.h"

namespace devo::train {

struct Batch {
  torch::Tensor colour;      ///< [B, 3, 3, H, W] RGB in [0, 1]: frames target, prev, next
  torch::Tensor colour_aug;  ///< the same after colour jitter (what the networks see)
  torch::Tensor k;           ///< [B, 3, 3] intrinsics at H x W (pixel centres at integers)
  std::vector<std::string> ids;
  torch::Tensor replay;  ///< [B] bool: the sample comes from the replay set (Triplet::replay)
};

/// The jitter of one sample (torchvision ColorJitter(0.2, 0.2, 0.2, 0.1) factors), applied in
/// the fixed order brightness, contrast, saturation, hue.
struct ColourJitter {
  double brightness = 1.0, contrast = 1.0, saturation = 1.0, hue = 0.0;
};

/// Applies `jitter` to an RGB CV_32FC3 image in [0, 1] (in place; result clamped to [0, 1]).
void ApplyColourJitter(const ColourJitter& jitter, cv::Mat* rgb);

/// `bgr` (CV_8UC3, any size) as the networks see it: [3, height, width] RGB in [0, 1], resized
/// as a batch's frames are (no augmentation).
torch::Tensor ImageTensor(const cv::Mat& bgr, int height, int width);

/// Builds one batch from `indices` of `dataset`; `epoch` seeds the augmentation.
Batch MakeBatch(const TripletDataset& dataset, const std::vector<size_t>& indices, int height,
                int width, const TrainAugmentOptions& augment, uint64_t seed, int64_t epoch);

class BatchLoader {
 public:
  /// `first_step` is where a resumed training continues. With `shards` > 1 (data-parallel
  /// training) it loads shard `shard` of every global batch of optim.batch_size samples: the
  /// consecutive optim.batch_size / shards samples from position shard * that.
  BatchLoader(const TripletDataset& dataset, const TrainConfig& config, int64_t first_step,
              int shard = 0, int shards = 1);
  ~BatchLoader();
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;

  /// Steps per epoch (the last incomplete batch of an epoch is dropped).
  int64_t steps_per_epoch() const { return steps_per_epoch_; }
  /// The batch of the next step (waits for it; rethrows a loading error).
  Batch Next();
  /// Sample indices of `step`'s global batch (for tests).
  std::vector<size_t> IndicesOf(int64_t step) const;
  /// The indices of this loader's shard of `step`.
  std::vector<size_t> ShardOf(int64_t step) const;

 private:
  void Launch();
  const TripletDataset& dataset_;
  TrainConfig config_;
  int64_t steps_per_epoch_ = 0;
  int64_t next_launch_ = 0;
  int shard_ = 0, shards_ = 1;
  std::deque<std::future<Batch>> pending_;
};

}  // namespace devo::train
