# devo run: the one default configuration (used when --config is absent), every key with its
# default and meaning. The same keys serve synthetic sequences and real KITTI (grey or colour):
# what depends on the data is estimated from it (the photometric sigma, the model's metric
# scale from its meta.json, the map's uncertainty bound from each keyframe's median).
# Unknown keys are errors; a config file lists only the keys it changes.
threads: 0               # LibTorch threads for DevNet; 0: 1 while refine.overlap runs Ceres beside
                         # it (a core each on 2 cores), else 2
work_width: 640          # images are processed at most this wide (aspect kept, intrinsics scaled)
min_frame_contrast: 2.0  # a frame whose grey levels vary less than this standard deviation is
                         # blank (black or washed out, a lens cap): skipped like an unreadable
                         # frame, its pose interpolated (summary.json blank_frames); 0: off
static_frame_difference: 0.07  # a frame differing from the one before by less than this mean
                         # absolute difference (quarter size, each normalised to zero mean and
                         # unit deviation: exposure does not count) shows a standing camera: it
                         # keeps the pose before, the networks skip it (static_frames); 0: off
window: 6                # keyframes in the sliding window refined together
checkpoint_every: 50     # frames between saved states (state.json) for --resume
oracle_depth: false      # use the sequence's depth_2/ (KITTI depth PNGs: a synthetic sequence's exact
                         # depth, or tools/stereo_depth.py's) instead of DevNet's: a ceiling, not VO
network_scale: 0        # metres per network unit of DevNet's depth and translation; 0: the model's
                         # own (meta.json metres_per_unit, found by `devo calibrate`); a value
                         # overrides it (summary.json scale.source says which was used)
camera_height:           # metric scale from the camera's known height above the road
  height_m: 0            # metres (KITTI 1.65; --camera-height sets it); 0: off. When a keyframe is
                         # final, the road plane is fitted to its refined points in the lower
                         # image (RANSAC, normal within 5 deg of the camera's down axis); known /
                         # fitted height is its scale. The map takes the median of the scales so
                         # far; the trajectory (written at the end) as below
  window: 0              # 0: one scale for the whole trajectory (the median of every keyframe's);
                         # N: a running median of N keyframes centred on each (follows drift)
  road_alignment: false  # true: each keyframe's plane by aligning its road pixels with the next
                         # keyframe's (plane-induced homography, refined motion; the points' plane
                         # where it fails). Off: measured worse on the real KITTI excerpt
                         # (docs/results.md "The road plane by direct alignment")
keyframe:                # a keyframe when the newest keyframe's points, moved by the frame's
                         # predicted motion, flow far enough (DSO): the shares below add to >= 1
  max_gap: 8             # ... or at least every this many frames
  flow_t: 0.0223         # rms flow without rotation (parallax) that alone makes a keyframe, as a
                         # share of width + height (DSO: 25 px at 640x480)
  flow: 0.0446           # the same for the whole flow (DSO: 50 px at 640x480)
  exposure_log: 0.5      # |log| of the exposure ratio to the keyframe that alone makes one
  rmse_ratio: 2.0        # tracking error this many times the first on the keyframe: next is one
tracking:
  enabled: true          # every frame tracked directly against the newest keyframe (with refine);
                         # false: frames between keyframes take the pose network's chain
  levels: 3              # coarse-to-fine pyramid levels (each halves the image)
  window_points: true    # against the points of every window keyframe moved into the newest
                         # (DSO's reference: depths refined over several windows, more points);
                         # false: the newest keyframe's own points only
  max_iterations: 8      # Levenberg-Marquardt iterations per level
  huber: 9               # Huber threshold of its photometric residuals (grey levels)
  search_deg: 4          # before the solve, try the network's rotation at yaw offsets of every
                         # degree up to this (and pitch +-1 deg) on the coarsest level and start
                         # from the cheapest (DSO-style hypotheses); where one moves the start,
                         # the guess is solved too and kept if it ends 2 % cheaper; 0: off
  min_inlier_share: 0.2  # fewer pattern pixels under huber: tracking failed, the network's
                         # motion is kept (summary.json tracking.failed)
  min_points: 20         # fewer points seen: failed likewise
  max_exposure_log: 1.0  # |log| of the tracked gain against the network's above this: failed
                         # (the affine model explains a black or flat frame by a gain near 0)
refine:
  enabled: true          # false: the raw pose-network chain (no tracking, no Ceres)
  overlap: true          # refine the window on a worker thread while DevNet runs on the next
                         # frame (same results as one after the other)
  max_iterations: 3      # Levenberg-Marquardt iterations per pyramid level (DSO: 1-6)
  threads: 1             # Ceres threads (1 keeps runs bit-exact across --resume; more also turn
                         # off the cache of each keyframe pair's motion)
  optimize_depth: true   # the points' inverse depths as variables (Schur-eliminated), each with
                         # a prior from DevNet's depth weighted by its uncertainty (D3VO)
  cell_px: 24            # one point per cell x cell block: the highest gradient above the threshold
  pyramid_levels: 1      # coarse-to-fine levels of the window solve, each halving the images
  gradient_threshold: 8  # minimum gradient magnitude of a point (grey levels per pixel)
  huber: 9               # Huber threshold of the photometric residuals (grey levels)
  photometric_sigma: 0   # grey levels dividing them against the priors; 0: estimated per window
                         # (1.4826 x median |residual| at the initial poses)
  depth_weight: 0        # weight of the relative depth-consistency residual (0: none)
  depth_prior_weight: 1  # weight of the inverse-depth prior
  prior_rotation_deg: 0.5    # sigma of the prior towards the pose network's relative rotation
  prior_translation_m: 0.1   # sigma of the prior towards its relative translation
  occlusion_threshold: 0.15  # a point/keyframe pair whose depths disagree more is skipped (in
                             # the window, and in the tracking reference: an older keyframe's
                             # point hidden in the newest keyframe is not tracked)
  max_depth_m: 80        # farther points are not used
  marginalize: true      # the keyframe leaving the window and its points become a Gaussian prior
                         # on the keyframes that stay (Schur complement); false: dropped
  epipolar_search: true  # a new keyframe's points start where a search along their epipolar
                         # lines in the keyframe before matches best, within +-2 sigma of the
                         # network's depth (DSO's point tracking); false: at the network's depth
map:
  enabled: true          # fuse final keyframes into map.bt / map.ot and cloud.pcd / cloud.ply
  resolution_m: 0.25     # OctoMap leaf size
  max_range_m: 30        # rays are cut here (beyond: free space only)
  min_depth_m: 1.0       # nearer pixels are skipped
  pixel_step: 4          # every n-th pixel in both directions
  max_relative_uncertainty: 0.3  # skip pixels whose DevNet uncertainty / depth is above this ...
  uncertainty_vs_median: 1.25    # ... and above this x the keyframe's median uncertainty / depth
                                 # (a model's uncertainty has its own scale); 0: the bound alone
  prob_hit: 0.7          # OctoMap sensor model
  prob_miss: 0.4
  clamp_min: 0.12
  clamp_max: 0.97
  cloud_voxel_m: 0.1     # voxel grid of the exported point cloud
  outlier_removal: true  # PCL statistical outlier removal (20 neighbours, 2 sigma)
  min_spacing_m: 2.0     # fuse a final keyframe only this far from the last fused one (or ...
  min_turn_deg: 10       # ... turned this much); 0: every keyframe (at ~1 m a frame nearly
                         # every frame is a keyframe and neighbouring depth maps overlap)
adapt:                   # devo run --adapt online: the networks learn the sequence as it runs
  mode: off              # off or online (devo run --adapt sets it)
  every_frames: 40       # an update starts every 40 frames on the frames so far; its weights
                         # are swapped in when the next starts (fixed frames: deterministic);
                         # 40 kept 83-86 % of the frame rate on 2 cores over 300 frames
                         # (docs/results.md, "Online adaptation's checkpoints")
  steps: 1               # optimiser steps an update (the training objective, no ground truth)
  batch_size: 2          # triplets a step: the newest and random ones of the buffer
  scales: 4              # scales of the objective (1..4; fewer is cheaper)
  objective: photometric # photometric (L_p, smoothness, L_r: no source depth rendered, half
                         # the cost) or full (the training objective with L_d and M_o)
  buffer_frames: 100     # recent frames kept for the triplets (a replay buffer)
  lr: 0.0001             # Adam, constant (CoVIO / CL-SLAM's online rate)
  parts: decoders        # decoders (depth and pose decoders, encoders fixed) or all
  threads: 1             # the worker's LibTorch threads
  nice: 10               # the worker thread's nice value (0..19): the tracker goes first
  seed: 7                # the updates' sampling, augmentation and planes
