# Ablation row "K = 16 planes" (scripts/ablation.sh): the shared settings of every row, then this row's
# one change. Rows differ only where the comment says; unlisted keys take the defaults of
# configs/train_synthetic.yaml.
model:
  planes: 16
  height: 64
  width: 224
  min_depth_m: 0.1
  max_depth_m: 100.0
  softplus_density: true
loss:
  occlusion_mask: true
  depth_consistency: true
  brightness: true
init_forward_m: 0.1   # the pose head starts at 0.1 m forward (as the demo model)
optim:
  batch_size: 4
  max_steps: 300
  lr: 0.0002
  lr_step_epochs: 100
  seed: 256
  threads: 2
  workers: 2
  checkpoint_every: 100
  log_every: 20
