# Training config of the bundled demo model (models/devnet_r18_k24_96x320): ResNet-18,
# K = 24 planes, 96x320, trained from scratch on synthetic sequences of seeds 11-16 (see
# models/README.md for the exact commands). Every key of a training config is listed in
# configs/train_synthetic.yaml with its meaning.
data:
  kind: odometry
model:
  depth_layers: 18
  pose_layers: 18
  planes: 24
  height: 96
  width: 320
  min_depth_m: 0.1
  max_depth_m: 100.0
  storage: float16   # the final model/ only (checkpoints keep float32)
  softplus_density: true  # ReLU heads collapsed to a constant depth from scratch (see README)
loss:
  alpha: 0.001
  beta: 0.001
  eta: 0.01
  gamma: 0.1
optim:
  batch_size: 4
  max_steps: 3000
  lr: 0.0002
  lr_step_epochs: 5
  lr_gamma: 0.1
  seed: 256
  threads: 2
  workers: 2
  prefetch: 2
  checkpoint_every: 200
  log_every: 20
init_forward_m: 0.1  # the pose head starts at 0.1 m forward (see models/README.md)
