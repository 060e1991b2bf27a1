// Options of `devo train` (self-supervised DevNet training), read from YAML by the one config
// loader; every key is listed in configs/train_synthetic.yaml with its meaning.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/net/model_spec.h"

namespace devo {

class ConfigReader;
class ConfigWriter;

struct TrainDataOptions {
  /// "odometry" (KITTI odometry layout, also what `devo synth` writes), "kitti_raw" (a
  /// Monodepth2/Eigen split file under `split`) or "kitti_raw_drive" (`root` is one KITTI raw
  /// drive folder, <date>/<drive>_sync: every frame with both neighbours).
  std::string kind = "odometry";
  std::string root;                    ///< dataset root (kitti_raw_drive: the drive folder)
  std::string split;                   ///< split file (kitti_raw)
  std::vector<std::string> sequences;  ///< odometry sequences ("00" ...); empty: all found
  int camera = 2;                      ///< odometry camera (2 colour left)
  int frame_step = 1;                  ///< source frames at -step and +step
  /// Replay against forgetting (fine-tuning, `devo adapt`): this share of every batch's
  /// samples comes from the odometry root `replay_root` (its `replay_sequences`, empty: all);
  /// 0: no replay.
  double replay_fraction = 0.0;
  std::string replay_root;
  std::vector<std::string> replay_sequences;
};

struct TrainLossOptions {
  double alpha = 1e-3;  ///< smoothness weight (divided by 2^scale)
  double beta = 1e-3;   ///< depth-consistency weight L_d
  double eta = 1e-2;    ///< brightness regulariser weight L_r
  double gamma = 0.1;   ///< occlusion threshold of M_o (relative depth difference)
  double ssim_weight = 0.85;
  /// Fine-tuning against forgetting (learning without forgetting, Li & Hoiem 2016): the weight
  /// of |log D - log D_init| between the depth and the initial model's depth of the replayed
  /// samples' target frames (scale 0, the same input and planes), averaged over the batch.
  /// Needs init_model and data.replay_fraction > 0; 0: off.
  double distillation = 0.0;
  int scales = 4;  ///< scales used in the loss (1..4)
  bool automask = true;
  bool occlusion_mask = true;
  bool depth_consistency = true;
  bool brightness = true;
};

struct TrainOptimOptions {
  int batch_size = 4;
  int epochs = 20;
  int64_t max_steps = 0;  ///< stop after this many steps (0: epochs decide)
  double lr = 1e-4;
  int lr_step_epochs = 15;  ///< StepLR: multiply by lr_gamma every this many epochs
  double lr_gamma = 0.1;
  uint64_t seed = 256;
  int threads = 2;   ///< LibTorch intra-op threads
  int workers = 2;   ///< data loading threads
  int prefetch = 2;  ///< batches loaded ahead
  int64_t checkpoint_every = 500;
  int64_t log_every = 10;  ///< steps between flushes of the JSON-lines log
  int max_bad_steps = 20;  ///< consecutive non-finite steps before the run stops
  double max_minutes = 0;  ///< stop after this much training time (0: no limit)
  /// Fine-tuning: the BatchNorm layers normalise with the initial model's running statistics
  /// and leave them unchanged (their scale and shift still learn).
  bool freeze_batch_norm = false;
  /// false: the pose encoder and decoder keep the initial model's weights and statistics
  /// (fine-tuning depth alone against the initial model's motion); needs init_model.
  bool train_pose = true;
};

/// Early stopping on a fixed validation set: the objective of `samples` evenly spaced training
/// triplets (the target data, not the replay; no augmentation, fixed planes, the model in
/// inference mode), computed before the first step and every `every` steps. The final model
/// is the best one evaluated; training stops when `patience` evaluations in a row improved on
/// the best by less than `min_improvement` (relative).
struct TrainValidationOptions {
  int64_t every = 0;  ///< 0: no validation
  int samples = 16;
  int patience = 4;
  double min_improvement = 0.005;
};

struct TrainAugmentOptions {
  bool flip = true;
  bool colour_jitter = true;
};

struct TrainConfig {
  TrainDataOptions data;
  ModelSpec model;  ///< architecture (step/note ignored)
  TrainLossOptions loss;
  TrainOptimOptions optim;
  TrainAugmentOptions augment;
  TrainValidationOptions validation;
  std::string init_model;  ///< optional model folder to start from
  /// From scratch: the pose network starts at this forward motion (metres along the first
  /// camera's +z, i.e. second_from_first t_z = -init_forward_m); 0 leaves the head's bias at
  /// zero. A prior for forward-driving data: a from-scratch pose network otherwise explains
  /// forward motion by rotation and sideways translation (see models/README.md).
  double init_forward_m = 0.0;
  /// Share of init_model's weights in the final model (WiSE-FT, Wortsman et al. 2022): the
  /// model written to model/ is init_blend x initial + (1 - init_blend) x trained, parameters
  /// and BatchNorm statistics alike. It gives back part of what fine-tuning forgot of the
  /// initial model's domain for part of the gain. 0: the trained model as it is.
  double init_blend = 0.0;
  /// A forgetting guard on the blend: the share starts at init_blend and rises by 0.1 (to at
  /// most 0.9) until the blended model's error on a forgetting check (TrainHooks::
  /// forgetting_error; devo adapt's: Abs Rel on held-out synthetic frames of the initial
  /// model's training world) is within this relative rise over the initial model's error.
  /// Needs init_blend > 0 and the hook; 0: off (the share is init_blend).
  double forgetting_budget = 0.0;
  /// Storage of the final model/ folder: "float32" or "float16" (half the size; the demo
  /// model). Checkpoints always keep float32.
  std::string final_storage = "float32";
};

/// Reads every key of a training config (see configs/) over `base` (keys absent keep its
/// values), then Finish() (unknown keys are errors). Range checks name the key and line.
TrainConfig ReadTrainConfig(ConfigReader& reader, const TrainConfig& base = TrainConfig{});
void WriteTrainConfig(const TrainConfig& config, ConfigWriter* writer);

}  // namespace devo
