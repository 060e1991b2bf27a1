# devo adapt: the adaptation defaults, read first; a --config file's keys go over them (every
# key of configs/train_synthetic.yaml may be given). Measured in docs/results.md ("devo adapt").
data:
  replay_fraction: 0.25  # a quarter of every batch replays synthetic frames of the model's
                         # training world (devo adapt renders 60 at the model's resolution)
                         # against forgetting (CoVIO-style replay), other ones each epoch
loss:
  distillation: 1.0      # the replayed frames' depth pinned to the original model's
                         # (learning without forgetting): |log D - log D_original|
init_blend: 0.3          # the output is 0.3 x the original weights + 0.7 x the adapted ones
                         # (WiSE-FT): less forgetting for a little of the gain
forgetting_budget: 0.03  # ... or more of the original's (steps of 0.1), until the Abs Rel on
                         # 200 frames of its training world that it never saw (seeds 23-30)
                         # is within 3 % of the original's (0: off)
optim:
  batch_size: 4
  lr: 0.0001             # CoVIO / CL-SLAM's online adaptation rate; Adam
  lr_step_epochs: 1000   # a constant rate (the epochs of a short sequence are a few steps)
  max_steps: 600         # an upper bound; early stopping usually ends sooner (--steps, --minutes)
  max_minutes: 25        # and a time bound, so the whole command stays within 30 minutes on a
                         # slow 2-core machine (600 steps took 31 min on one; --minutes)
  checkpoint_every: 50   # --resume continues from here
validation:
  every: 25              # the objective on fixed triplets of the sequence every 25 steps
  samples: 16
  patience: 4            # 100 steps without a 0.5 % improvement end the adaptation
  min_improvement: 0.005
