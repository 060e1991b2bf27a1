# Stage 4 of the bundled model, second half: 300 steps at 1e-5 on the same 24 sequences from
# the first half's last checkpoint (stage 2's schedule ended the same way: 1e-4, then 1e-5).
# Its output is models/devnet_r18_k24_96x320. Commands: models/README.md.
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
  max_steps: 300
  lr: 0.00001
  lr_step_epochs: 1000
  seed: 260
  threads: 2
  workers: 2
  prefetch: 2
  checkpoint_every: 100
  log_every: 20
init_model: runs/stage4/checkpoints/step_00001000   # stage 4's last checkpoint (float32)
