# Stage 6 candidate (2026-12-22): a "soup" of stage 4 and stage 5's second attempt. The
# training is that attempt's (configs/train_demo_stage5_depth.yaml: the depth network alone on
# the summer look, seeds 61-68, half of every batch replaying stage 4's worlds with their depth
# pinned to stage 4's, the pose network frozen; 990 steps), continuing the bundled stage 4, and
# the model written is half stage 4's weights and half the last step's (init_blend: 0.5). That
# attempt passed every criterion of its rule but the excerpt's camera-height run, whose ratio
# stage 4 kept; the blend is meant to keep both. Data: runs/stage6_data, rendered as
# docs/results.md ("The summer look") says for stage 5. The rule that decides it, written
# before it trained, is in docs/results.md ("Stage 6: half stage 4, half stage 5").
data:
  kind: odometry
  sequences: ["61", "62", "63", "64", "65", "66", "67", "68"]
  replay_fraction: 0.5
  replay_root: runs/stage6_data
  replay_sequences: ["11", "12", "13", "14", "41", "42", "43", "44"]
model:
  storage: float16
loss:
  alpha: 0.001
  beta: 0.001
  eta: 0.01
  gamma: 0.1
  distillation: 1.0
optim:
  batch_size: 4
  max_steps: 990
  lr: 0.0001
  lr_step_epochs: 1
  lr_gamma: 0.1
  seed: 262
  threads: 2
  workers: 2
  prefetch: 2
  checkpoint_every: 100
  log_every: 20
  train_pose: false
init_model: models/devnet_r18_k24_96x320
init_blend: 0.5
