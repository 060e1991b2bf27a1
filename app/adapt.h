// `devo adapt`: self-supervised fine-tuning of a model on the user's own sequence (its frames
// only; ground truth is never read), with a replay of synthetic frames from the model's
// training domain against forgetting, early stopping on the sequence's own objective, and
// the metric scale anchored to the original model's depth on the sequence.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "core/config/train_config.h"

namespace devo::app {

struct AdaptRequest {
  std::filesystem::path sequence;  ///< KITTI odometry sequence folder or root, or raw drive
  std::string seq;                 ///< sequence id under an odometry root
  int camera = 2;
  std::filesystem::path model;   ///< the model to adapt (unchanged)
  std::filesystem::path out;     ///< the adapted model folder written
  std::filesystem::path work;    ///< training folder (checkpoints, log); empty: OUT.adapt
  std::filesystem::path config;  ///< train config YAML over the adaptation defaults
  int64_t steps = -1;            ///< overrides optim.max_steps
  double minutes = -1;           ///< overrides optim.max_minutes
  int threads = 0;
  bool resume = false;
  std::function<bool()> stop_requested;
};

struct AdaptResult {
  std::filesystem::path model_dir;
  int64_t steps = 0, best_step = 0;
  double loss_before = 0, loss_after = 0;
  double metres_per_unit = 0, seconds = 0;
  std::string stop_reason;
  bool stopped = false;  ///< a signal stopped it (checkpoint kept in `work`, --resume goes on)
};

/// The adaptation defaults: configs/adapt.yaml of the source tree (with their reasons).
TrainConfig AdaptDefaults();

/// Runs the adaptation. Throws ConfigError/IoError on bad input (naming the file).
AdaptResult Adapt(const AdaptRequest& request);

}  // namespace devo::app
