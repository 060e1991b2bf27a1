// The training loop of `devo train`: Adam with a step schedule, checkpoints that a killed run
// resumes from exactly, a JSON-lines log of every step's loss terms, progress with rate and
// ETA, and a guard against non-finite steps. Torch-free interface.
//
// Output folder:
//   config.yaml                  the effective config
//   train_log.jsonl              one JSON object a step (rewritten whole, through a rename)
//   checkpoints/step_NNNNNNNN/   model folder (meta.json, model.pt) + optimizer.pt + state.json
//   checkpoints/latest           name of the newest complete checkpoint (written last)
//   model/                       the final model folder (with validation: the best one)
//   best/                        with validation: the best model so far
//   summary.json                 steps, bad steps, seconds, samples per second, final terms
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/config/train_config.h"
#include "core/train/distributed_options.h"

namespace devo::train {

struct TrainSummary {
  int64_t steps = 0;         ///< steps done in total (including those before a resume)
  int64_t bad_steps = 0;     ///< non-finite steps skipped
  int64_t resumed_from = 0;  ///< step the run continued from (0: fresh)
  double seconds = 0;        ///< wall time of this invocation
  double samples_per_s = 0;  ///< of this invocation
  double final_loss = 0;     ///< mean total loss over the last logged steps
  bool stopped = false;      ///< stop_requested ended it early (checkpoint written, no model)
  /// "steps" (all done), "plateau" (validation patience ran out), "time" (optim.max_minutes),
  /// "signal" (stopped).
  std::string stop_reason = "steps";
  /// With validation: the objective before the first step (NaN when the run resumed past it
  /// from an older checkpoint), the best one, and the step of the best (the final model's).
  double validation_before = 0, validation_best = 0;
  /// The objective of the model written to model/: the best one's, or with init_blend the
  /// blended model's, evaluated on the same samples.
  double validation_final = 0;
  /// The share of the initial model's weights in model/ (init_blend, or what the forgetting
  /// guard raised it to), the initial model's forgetting error and (share, error) of each
  /// blend the guard evaluated, in order (empty without the guard).
  double init_blend = 0;
  double forgetting_initial = 0;
  std::vector<std::pair<double, double>> forgetting;
  int64_t best_step = -1;
  std::filesystem::path model_dir;
};

struct TrainHooks {
  /// Called after every step with (step, total loss); tests use it.
  std::function<void(int64_t, double)> on_step;
  bool show_progress = true;
  /// Asked after every step; true: a checkpoint of the steps so far is written and training
  /// returns with TrainSummary::stopped (no final model; --resume continues).
  std::function<bool()> stop_requested;
  /// The forgetting check of forgetting_budget: an error of the model folder given (lower is
  /// better), asked of init_model and of each candidate blend.
  std::function<double(const std::filesystem::path& model_dir)> forgetting_error;
};

/// Trains as `config` says into `out`. With `resume`, continues from the newest checkpoint in
/// `out` (exactly: same batches, planes, optimiser state). Throws ConfigError/IoError on bad
/// input, DataError when non-finite steps persist.
///
/// Data-parallel (`distributed.world_size` > 1): every rank runs this with its own rank and
/// the same config; optim.batch_size is the global batch, each rank computes its equal shard
/// of it (BatchNorm statistics synchronised over the ranks, L_d's normaliser summed over
/// them), the gradients are summed over the ranks after backward, and every rank takes the
/// same optimiser step: the result is one process's on the global batch, up to the order of
/// float sums. Rank 0 alone reads and writes `out` (checks, resume, logs, checkpoints, the
/// final model) and gives its start to the others; a signal to any rank stops the group after
/// the same step. A rank that dies or hangs longer than the timeout makes the others throw
/// PeerError.
TrainSummary RunTraining(const TrainConfig& config, const std::filesystem::path& out, bool resume,
                         const TrainHooks& hooks = {}, const DistributedOptions& distributed = {});

}  // namespace devo::train
