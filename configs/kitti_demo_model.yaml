# devo run on real KITTI odometry with the bundled demo model (trained on synthetic streets
# only): kitti_odometry.yaml's keys with the model's scale and its map filter. No key of the
# backend is set here (the previous backend's per-sequence keys, chosen on the 06 excerpt,
# are gone: see the README's odometry table).
network_scale: 23.3      # the demo model's metres per network unit (configs/synthetic.yaml)
map:
  max_relative_uncertainty: 0.6  # the demo model's sigma / depth is 0.44-0.65
