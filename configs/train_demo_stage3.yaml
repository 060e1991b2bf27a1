# An experiment, not the bundled model: a third stage of domain randomisation across looks.
# It continues the stage-2 model (the bundled model until stage 4; git 72f6d69) on 24 synthetic sequences:
# seeds 11-22 in the default look (stage 2's data) and seeds 23-34 in three other looks
# (overcast, autumn, tall-camera). Low-sun is held out as the unseen look. Measured in
# docs/results.md ("Domain randomisation across looks"): better on the unseen look, worse on
# kitti_raw_tiny and the held-out seeds, so it did not replace the bundled model. The commands
# are in models/README.md.
data:
  kind: odometry
model:
  storage: float16
loss:
  alpha: 0.001
  beta: 0.001
  eta: 0.01
  gamma: 0.1
optim:
  batch_size: 4
  max_steps: 1000
  lr: 0.0001
  lr_step_epochs: 1000
  seed: 258
  threads: 2
  workers: 2
  prefetch: 2
  checkpoint_every: 100
  log_every: 20
init_model: runs/stage2_model/models/devnet_r18_k24_96x320   # git 72f6d69's bundled model
