# devo run on devo synth sequences (640x192, ~1 m a frame): as kitti_odometry.yaml, with the
# map tuned to the synthetic street. Every other key keeps its default.
work_width: 640
window: 6
map:
  resolution_m: 0.25
  max_range_m: 25
