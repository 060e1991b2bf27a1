# Stage 5 of the bundled model, first half: the summer look (devo synth --look summer: the
# suburb with taller trees under a high sun, dappled shadows on the road, the sun's direction
# and the road's brightness drawn per world). It continues the stage-4 model (extracted from
# git 5c0c860 into runs/stage4_model) for 300 steps at 1e-4 on 16 synthetic sequences of 200
# frames: seeds 61-68 in the summer look, and a replay of stage 4's worlds, seeds 11-14 (town)
# and 41-44 (suburb). The second half is configs/train_demo_stage5b.yaml. Commands and what
# it measured: docs/results.md ("The summer look"); models/README.md in brief.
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
  lr: 0.0001
  lr_step_epochs: 1000
  seed: 261
  threads: 2
  workers: 2
  prefetch: 2
  checkpoint_every: 100
  log_every: 20
init_model: runs/stage4_model/models/devnet_r18_k24_96x320
