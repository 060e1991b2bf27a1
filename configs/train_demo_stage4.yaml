# Stage 4 of the bundled model, first half: the suburb's depth layout (devo synth --look
# suburb: lawns, hedges, trees, houses set back 10-25 m) added to the town. It continues the
# stage-2 model (the bundled model until this stage, extracted from git 72f6d69 into
# runs/stage2_model) for 1000 steps at 1e-4 on 24 synthetic sequences: seeds 11-22 in the
# default look (stage 2's data) and seeds 41-52 in the suburb. The second half is
# configs/train_demo_stage4b.yaml. Commands: models/README.md; what it measured:
# docs/results.md ("The suburb's layout").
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
  seed: 259
  threads: 2
  workers: 2
  prefetch: 2
  checkpoint_every: 100
  log_every: 20
init_model: runs/stage2_model/models/devnet_r18_k24_96x320
