# Stage 5, second attempt: the summer look for the depth network alone. It
# continues the stage-4 model (extracted from git 5c0c860 into runs/stage4_model) on the
# summer look's seeds 61-68, with half of every batch replayed from stage 4's worlds (seeds
# 11-14, town, and 41-44, suburb) and those frames' depth pinned to stage 4's (distillation);
# the pose network keeps stage 4's weights. The first attempt (configs/train_demo_stage5.yaml)
# trained everything on the same frames without the distillation: the held-out suburb and the
# excerpt's pose-network chain got worse. One run with the teacher stage 4 throughout: an
# epoch is 792 steps (1584 summer triplets, as many replayed, 2 + 2 a batch), so the rate is
# 1e-4 for 792 steps, then 1e-5 for 198. Data: runs/stage5_data, rendered as docs/results.md
# ("The summer look") says.
data:
  kind: odometry
  sequences: ["61", "62", "63", "64", "65", "66", "67", "68"]
  replay_fraction: 0.5
  replay_root: runs/stage5_data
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
init_model: runs/stage4_model/models/devnet_r18_k24_96x320
