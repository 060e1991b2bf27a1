# Second stage of the bundled demo model (models/devnet_r18_k24_96x320): continues the
# first stage's model (configs/train_demo.yaml, 3000 steps on seeds 11-16) on twelve synthetic
# sequences (seeds 11-22, 3576 triplets) with a warm restart of Adam: 1e-4 for one epoch
# (894 steps), then 1e-5 to step 1000. See models/README.md for the exact commands. Every key of a
# training config is listed in configs/train_synthetic.yaml with its meaning.
data:
  kind: odometry
model:
  storage: float16   # the final model/ only (checkpoints keep float32); the rest comes from init_model
loss:
  alpha: 0.001
  beta: 0.001
  eta: 0.01
  gamma: 0.1
optim:
  batch_size: 4
  max_steps: 1000
  lr: 0.0001
  lr_step_epochs: 1
  lr_gamma: 0.1
  seed: 257
  threads: 2
  workers: 2
  prefetch: 2
  checkpoint_every: 200
  log_every: 20
init_model: runs/demo_train/model   # the first stage's final model (see models/README.md)
