# devo run on devo synth sequences (640x192, ~1 m a frame): as kitti_odometry.yaml, with the
# map tuned to the synthetic street. Every other key keeps its default.
work_width: 640
window: 6
map:
  resolution_m: 0.25
  max_range_m: 25
  max_relative_uncertainty: 0.6  # the demo model spreads its weights: sigma / depth is 0.44-0.65 (median 0.54)
# The demo model's scale, calibrated once on its training sequences (seeds 11-16, every 10th
# frame: median ratio of true to predicted depth 20.92 +- 0.75, `devo eval-depth --model
# models/devnet_r18_k24_96x320 --data TRAIN_ROOT --every 10`), so that the keyframe, refine
# and map keys are in metres. Another model needs its own value (or 1).
network_scale: 23.3
