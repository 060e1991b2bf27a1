# Stage 5 of the bundled model, second half: 100 steps at 1e-5 on the same data, from the
# first half's last checkpoint (configs/train_demo_stage5.yaml), as stages 2 and 4 ended.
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
  max_steps: 100
  lr: 0.00001
  lr_step_epochs: 1000
  seed: 262
  threads: 2
  workers: 2
  prefetch: 2
  checkpoint_every: 100
  log_every: 20
init_model: runs/stage5/checkpoints/step_00000300   # the first half's last checkpoint (float32)
