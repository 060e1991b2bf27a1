#include "core/config/train_config.h"

#include <cmath>

#include <fmt/format.h>

#include "core/config/config_reader.h"

namespace devo {

TrainConfig ReadTrainConfig(ConfigReader& r, const TrainConfig& base) {
  TrainConfig c = base;
  r.Read("data.kind", &c.data.kind);
  r.Read("data.root", &c.data.root);
  r.Read("data.split", &c.data.split);
  r.Read("data.sequences", &c.data.sequences);
  r.Read("data.camera", &c.data.camera);
  r.Read("data.frame_step", &c.data.frame_step);
  r.Read("data.replay_fraction", &c.data.replay_fraction);
  r.Read("data.replay_root", &c.data.replay_root);
  r.Read("data.replay_sequences", &c.data.replay_sequences);
  if (c.data.kind != "odometry" && c.data.kind != "kitti_raw" && c.data.kind != "kitti_raw_drive") {
    r.Fail("data.kind",
           fmt::format("expected odometry, kitti_raw or kitti_raw_drive, got '{}'", c.data.kind));
  }
  if (c.data.frame_step < 1) r.Fail("data.frame_step", "must be at least 1");
  if (!(c.data.replay_fraction >= 0 && c.data.replay_fraction < 1)) {
    r.Fail("data.replay_fraction", "must be in [0, 1)");
  }

  ModelSpec& m = c.model;
  r.Read("model.depth_layers", &m.depth_layers);
  r.Read("model.pose_layers", &m.pose_layers);
  r.Read("model.planes", &m.planes);
  r.Read("model.height", &m.height);
  r.Read("model.width", &m.width);
  r.Read("model.min_depth_m", &m.min_depth_m);
  r.Read("model.max_depth_m", &m.max_depth_m);
  r.Read("model.embedding_frequencies", &m.embedding_frequencies);
  r.Read("model.decoder", &m.decoder);
  r.Read("model.softplus_density", &m.softplus_density);
  r.Read("model.normalize_weights", &m.normalize_weights);
  r.Read("model.fx_norm", &m.fx_norm);
  r.Read("model.fy_norm", &m.fy_norm);
  r.Read("model.cx_norm", &m.cx_norm);
  r.Read("model.cy_norm", &m.cy_norm);
  r.Read("model.storage", &c.final_storage);
  if (c.final_storage != "float32" && c.final_storage != "float16") {
    r.Fail("model.storage", "expected float32 or float16");
  }
  if (m.height % 32 != 0 || m.width % 32 != 0 || m.height <= 0 || m.width <= 0) {
    r.Fail(r.Has("model.height") ? "model.height" : "model.width",
           "height and width must be positive multiples of 32");
  }
  if (m.planes < 2) r.Fail("model.planes", "needs at least 2 planes");

  TrainLossOptions& l = c.loss;
  r.Read("loss.alpha", &l.alpha);
  r.Read("loss.beta", &l.beta);
  r.Read("loss.eta", &l.eta);
  r.Read("loss.gamma", &l.gamma);
  r.Read("loss.ssim_weight", &l.ssim_weight);
  r.Read("loss.distillation", &l.distillation);
  r.Read("loss.scales", &l.scales);
  r.Read("loss.automask", &l.automask);
  r.Read("loss.occlusion_mask", &l.occlusion_mask);
  r.Read("loss.depth_consistency", &l.depth_consistency);
  r.Read("loss.brightness", &l.brightness);
  if (l.scales < 1 || l.scales > 4) r.Fail("loss.scales", "must be 1 to 4");
  if (l.gamma <= 0) r.Fail("loss.gamma", "must be positive");
  if (l.ssim_weight < 0 || l.ssim_weight > 1) r.Fail("loss.ssim_weight", "must be in [0, 1]");
  if (!(l.distillation >= 0 && std::isfinite(l.distillation))) {
    r.Fail("loss.distillation", "must be finite and not negative");
  }

  TrainOptimOptions& o = c.optim;
  r.Read("optim.batch_size", &o.batch_size);
  r.Read("optim.epochs", &o.epochs);
  r.Read("optim.max_steps", &o.max_steps);
  r.Read("optim.lr", &o.lr);
  r.Read("optim.lr_step_epochs", &o.lr_step_epochs);
  r.Read("optim.lr_gamma", &o.lr_gamma);
  r.Read("optim.seed", &o.seed);
  r.Read("optim.threads", &o.threads);
  r.Read("optim.workers", &o.workers);
  r.Read("optim.prefetch", &o.prefetch);
  r.Read("optim.checkpoint_every", &o.checkpoint_every);
  r.Read("optim.log_every", &o.log_every);
  r.Read("optim.max_bad_steps", &o.max_bad_steps);
  if (o.batch_size < 1) r.Fail("optim.batch_size", "must be at least 1");
  if (o.epochs < 1) r.Fail("optim.epochs", "must be at least 1");
  if (o.max_steps < 0) r.Fail("optim.max_steps", "must not be negative");
  if (o.lr <= 0) r.Fail("optim.lr", "must be positive");
  if (o.lr_step_epochs < 1) r.Fail("optim.lr_step_epochs", "must be at least 1");
  if (o.threads < 1) r.Fail("optim.threads", "must be at least 1");
  if (o.workers < 1) r.Fail("optim.workers", "must be at least 1");
  if (o.prefetch < 1) r.Fail("optim.prefetch", "must be at least 1");
  if (o.checkpoint_every < 1) r.Fail("optim.checkpoint_every", "must be at least 1");
  if (o.log_every < 1) r.Fail("optim.log_every", "must be at least 1");
  if (o.max_bad_steps < 1) r.Fail("optim.max_bad_steps", "must be at least 1");
  r.Read("optim.max_minutes", &o.max_minutes);
  if (!(o.max_minutes >= 0 && std::isfinite(o.max_minutes))) {
    r.Fail("optim.max_minutes", "must be finite and not negative");
  }
  r.Read("optim.freeze_batch_norm", &o.freeze_batch_norm);
  r.Read("optim.train_pose", &o.train_pose);

  TrainValidationOptions& v = c.validation;
  r.Read("validation.every", &v.every);
  r.Read("validation.samples", &v.samples);
  r.Read("validation.patience", &v.patience);
  r.Read("validation.min_improvement", &v.min_improvement);
  if (v.every < 0) r.Fail("validation.every", "must not be negative");
  if (v.samples < 1) r.Fail("validation.samples", "must be at least 1");
  if (v.patience < 1) r.Fail("validation.patience", "must be at least 1");
  if (!(v.min_improvement >= 0 && v.min_improvement < 1)) {
    r.Fail("validation.min_improvement", "must be in [0, 1)");
  }

  r.Read("augment.flip", &c.augment.flip);
  r.Read("augment.colour_jitter", &c.augment.colour_jitter);
  r.Read("init_model", &c.init_model);
  r.Read("init_forward_m", &c.init_forward_m);
  if (!std::isfinite(c.init_forward_m) || std::abs(c.init_forward_m) > 10) {
    r.Fail("init_forward_m", "must be a finite translation within +-10 m");
  }
  r.Read("init_blend", &c.init_blend);
  if (!(c.init_blend >= 0 && c.init_blend < 1)) r.Fail("init_blend", "must be in [0, 1)");
  r.Read("forgetting_budget", &c.forgetting_budget);
  if (!(c.forgetting_budget >= 0 && c.forgetting_budget < 1)) {
    r.Fail("forgetting_budget", "must be in [0, 1)");
  }
  r.Finish();
  return c;
}

void WriteTrainConfig(const TrainConfig& c, ConfigWriter* w) {
  w->Add("data.kind", c.data.kind);
  w->Add("data.root", c.data.root);
  w->Add("data.split", c.data.split);
  w->Add("data.sequences", c.data.sequences);
  w->Add("data.camera", c.data.camera);
  w->Add("data.frame_step", c.data.frame_step);
  w->Add("data.replay_fraction", c.data.replay_fraction);
  w->Add("data.replay_root", c.data.replay_root);
  w->Add("data.replay_sequences", c.data.replay_sequences);
  const ModelSpec& m = c.model;
  w->Add("model.depth_layers", m.depth_layers);
  w->Add("model.pose_layers", m.pose_layers);
  w->Add("model.planes", m.planes);
  w->Add("model.height", m.height);
  w->Add("model.width", m.width);
  w->Add("model.min_depth_m", m.min_depth_m);
  w->Add("model.max_depth_m", m.max_depth_m);
  w->Add("model.embedding_frequencies", m.embedding_frequencies);
  w->Add("model.decoder", m.decoder);
  w->Add("model.softplus_density", m.softplus_density);
  w->Add("model.normalize_weights", m.normalize_weights);
  w->Add("model.fx_norm", m.fx_norm);
  w->Add("model.fy_norm", m.fy_norm);
  w->Add("model.cx_norm", m.cx_norm);
  w->Add("model.cy_norm", m.cy_norm);
  w->Add("model.storage", c.final_storage);
  const TrainLossOptions& l = c.loss;
  w->Add("loss.alpha", l.alpha);
  w->Add("loss.beta", l.beta);
  w->Add("loss.eta", l.eta);
  w->Add("loss.gamma", l.gamma);
  w->Add("loss.ssim_weight", l.ssim_weight);
  w->Add("loss.distillation", l.distillation);
  w->Add("loss.scales", l.scales);
  w->Add("loss.automask", l.automask);
  w->Add("loss.occlusion_mask", l.occlusion_mask);
  w->Add("loss.depth_consistency", l.depth_consistency);
  w->Add("loss.brightness", l.brightness);
  const TrainOptimOptions& o = c.optim;
  w->Add("optim.batch_size", o.batch_size);
  w->Add("optim.epochs", o.epochs);
  w->Add("optim.max_steps", o.max_steps);
  w->Add("optim.lr", o.lr);
  w->Add("optim.lr_step_epochs", o.lr_step_epochs);
  w->Add("optim.lr_gamma", o.lr_gamma);
  w->Add("optim.seed", o.seed);
  w->Add("optim.threads", o.threads);
  w->Add("optim.workers", o.workers);
  w->Add("optim.prefetch", o.prefetch);
  w->Add("optim.checkpoint_every", o.checkpoint_every);
  w->Add("optim.log_every", o.log_every);
  w->Add("optim.max_bad_steps", o.max_bad_steps);
  w->Add("optim.max_minutes", o.max_minutes);
  w->Add("optim.freeze_batch_norm", o.freeze_batch_norm);
  w->Add("optim.train_pose", o.train_pose);
  w->Add("validation.every", c.validation.every);
  w->Add("validation.samples", c.validation.samples);
  w->Add("validation.patience", c.validation.patience);
  w->Add("validation.min_improvement", c.validation.min_improvement);
  w->Add("augment.flip", c.augment.flip);
  w->Add("augment.colour_jitter", c.augment.colour_jitter);
  w->Add("init_model", c.init_model);
  w->Add("init_forward_m", c.init_forward_m);
  w->Add("init_blend", c.init_blend);
  w->Add("forgetting_budget", c.forgetting_budget);
}

}  // namespace devo
