# devo run on real KITTI odometry with the bundled demo model (trained on synthetic streets
# only): as kitti_odometry.yaml, with the refinement set for a model whose depth is poor out
# of its domain (Abs Rel 0.31 on kitti_raw_tiny against 0.16 on held-out synthetic).
# Measured on ../shared/data/kitti_odometry_06_excerpt (51 frames, the only real sequence with
# images here, so these keys were chosen on the sequence they are reported on; see the
# README's odometry table for every variant tried):
#   kitti_odometry.yaml defaults: ATE (sim3) 1.625 m refined against 0.595 m raw
#   this file:                    ATE (sim3) 0.483 m refined against 0.595 m raw
network_scale: 23.3      # the demo model's metres per network unit (configs/synthetic.yaml)
map:
  max_relative_uncertainty: 0.6  # the demo model's sigma / depth is 0.44-0.65
refine:
  # The network's depth scale wanders from keyframe to keyframe on KITTI more than the pose
  # network's translation does: each keyframe's depth gets its own scale, handed on along the
  # trajectory, and the translation's scale comes from the pose prior.
  # Photometric residuals divided by their robust spread, so that the priors count.
  photometric_sigma: 0
  # Out of its domain the network's depth disagrees between keyframes: no depth residuals.
  depth_weight: 0
