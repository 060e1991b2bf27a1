# devo run: every key with its default and meaning (KITTI odometry, 1241x376 grey or colour).
# Unknown keys are errors; remove a key to keep its default.
threads: 2               # LibTorch threads for DevNet inference
work_width: 640          # images are processed at most this wide (aspect kept, intrinsics scaled)
window: 6                # keyframes in the sliding window refined together
checkpoint_every: 50     # frames between saved states (state.json) for --resume
oracle_depth: false      # use the sequence's ground-truth depth (synthetic depth_2/) instead of DevNet
keyframe:
  max_gap: 2             # a keyframe at least every this many frames
refine:
  enabled: true          # false: the raw pose-network chain (no Ceres)
  max_iterations: 10     # Levenberg-Marquardt iterations per pyramid level
  threads: 1             # Ceres threads (1 keeps runs bit-exact across --resume)
  optimize_depth: false  # inverse depths of the selected points as variables (prior: DevNet depth
                         # weighted by its uncertainty)
  cell_px: 24            # one point per cell x cell block: the highest gradient above the threshold
  pyramid_levels: 2      # coarse-to-fine levels, each halving the images
  gradient_threshold: 8  # minimum gradient magnitude of a point (grey levels per pixel)
  huber: 9               # Huber threshold of the photometric residuals (grey levels)
  depth_weight: 50       # weight of the relative depth-consistency residual
  depth_prior_weight: 1  # weight of the inverse-depth prior (with optimize_depth)
  prior_rotation_deg: 0.5    # sigma of the prior towards the pose network's relative rotation
  prior_translation_m: 0.1   # sigma of the prior towards its relative translation
  occlusion_threshold: 0.15  # a point/keyframe pair whose depths disagree more is skipped
  max_depth_m: 80        # farther points are not used
map:
  enabled: true          # fuse final keyframes into map.bt / map.ot and cloud.pcd / cloud.ply
  resolution_m: 0.25     # OctoMap leaf size
  max_range_m: 30        # rays are cut here (beyond: free space only)
  min_depth_m: 1.0       # nearer pixels are skipped
  pixel_step: 4          # every n-th pixel in both directions
  max_relative_uncertainty: 0.3  # skip pixels whose DevNet uncertainty / depth is above this
  prob_hit: 0.7          # OctoMap sensor model
  prob_miss: 0.4
  clamp_min: 0.12
  clamp_max: 0.97
  cloud_voxel_m: 0.1     # voxel grid of the exported point cloud
  outlier_removal: true  # PCL statistical outlier removal (20 neighbours, 2 sigma)
