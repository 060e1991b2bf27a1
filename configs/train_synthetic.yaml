# devo train: every key with its default and meaning. Unknown keys are errors.
data:
  kind: odometry         # odometry (KITTI odometry layout, also devo synth), kitti_raw (split
                         # file) or kitti_raw_drive (root is one drive folder: all its frames)
  root: ""               # dataset root (devo train --data sets it)
  split: ""              # kitti_raw: Monodepth2/Eigen split file (devo train --split sets it)
  sequences: []          # odometry sequences to use; empty: all under ROOT/sequences
  camera: 2              # odometry camera (2: left colour)
  frame_step: 1          # source frames at -step and +step
  replay_fraction: 0.0   # share of each batch from replay_root (fine-tuning against forgetting)
  replay_root: ""        # odometry root of the replay samples (devo adapt renders one)
  replay_sequences: []   # its sequences; empty: all
model:
  depth_layers: 18       # ResNet-18 or -50 depth encoder
  pose_layers: 18        # ResNet-18 or -50 pose encoder
  planes: 24             # K density planes (8, 16, 24, 32 in the paper's ablation)
  height: 192            # network input (multiples of 32)
  width: 640
  min_depth_m: 0.1       # plane range, uniform in inverse depth
  max_depth_m: 100.0
  embedding_frequencies: 3   # plane-depth embedding e(z)
  decoder: paper         # paper (Monodepth2 decoder + K heads + embedding) or released
  softplus_density: false    # softplus instead of ReLU density (the released code's option)
  normalize_weights: true    # divide rendered depth by the weight sum (released code)
  fx_norm: 0.58          # normalised intrinsics the model assumes without calibration
  fy_norm: 1.92
  cx_norm: 0.5
  cy_norm: 0.5
  storage: float32       # final model/ weights: float32 or float16
loss:
  alpha: 0.001           # smoothness weight (divided by 2^scale)
  beta: 0.001            # depth-consistency weight L_d
  eta: 0.01              # brightness regulariser weight L_r
  gamma: 0.1             # occlusion threshold of M_o (relative depth difference)
  ssim_weight: 0.85
  distillation: 0.0      # fine-tuning: weight of |log D - log D_init| on replayed samples (0: off)
  scales: 4              # scales in the loss (1..4)
  automask: true         # Monodepth2's identity automask M_i
  occlusion_mask: true   # M_o
  depth_consistency: true    # L_d
  brightness: true       # a I + b with L_r
optim:
  batch_size: 12
  epochs: 20
  max_steps: 0           # stop after this many steps (0: epochs decide)
  lr: 0.0001             # Adam
  lr_step_epochs: 15     # StepLR step (epochs)
  lr_gamma: 0.1
  seed: 256
  threads: 2             # LibTorch intra-op threads
  workers: 2             # data loading threads
  prefetch: 2            # batches loaded ahead
  checkpoint_every: 500  # steps between checkpoints (through a rename; --resume continues exactly)
  log_every: 10          # steps between flushes of train_log.jsonl
  max_bad_steps: 20      # consecutive non-finite steps before the run stops
  max_minutes: 0         # stop after this much training time, model written (0: no limit)
  freeze_batch_norm: false   # fine-tuning: BatchNorm keeps the initial model's statistics
  train_pose: true       # false: the pose network keeps the initial model's weights (needs init_model)
validation:              # early stopping; the final model is the best one evaluated
  every: 0               # steps between evaluations of the objective on fixed triplets (0: off)
  samples: 16            # evenly spaced target triplets, no augmentation, fixed planes
  patience: 4            # evaluations in a row without improvement that stop training
  min_improvement: 0.005 # relative improvement on the best that counts
augment:
  flip: true             # horizontal flip, p = 0.5
  colour_jitter: true    # brightness/contrast/saturation 0.8-1.2, hue +-0.1, p = 0.5, one per sample
init_model: ""           # start from this model folder
init_forward_m: 0.0      # from scratch: pose head starts at this forward motion (m); 0: zero bias
init_blend: 0.0          # share of init_model's weights in the final model (WiSE-FT); 0: none
forgetting_budget: 0.0   # with init_blend: raise the share by 0.1 until a forgetting check's
                         # error is within this relative rise over init_model's (devo adapt
                         # gives the check); 0: off
